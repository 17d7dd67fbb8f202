"""`kolk run` never loses a finished run, says every error in one line (a bug too, with its
traceback in a file), estimates before it allocates (--dry-run, refusals with --force to go on),
and no damaged scene ends in a traceback or a hang (hypothesis mutates the shipped scenes)."""
import contextlib
import io
import json
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coupling.cli import main as kolk_main
from sph_core import preflight

ROOT = Path(__file__).resolve().parents[1]
DAMBREAK = ROOT / "scenes" / "dambreak_2d.toml"


def main(argv) -> int:
    return kolk_main([str(a) for a in argv])


def test_an_out_holding_a_run_is_kept_unless_overwrite(tmp_path, capsys):
    assert main(["run", DAMBREAK, "--until", "0.1", "--out", tmp_path, "--quiet"]) == 0
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert main(["run", DAMBREAK, "--steps", "2", "--out", tmp_path, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path}: holds a run (run.json, checkpoint.h5, timeseries.h5): --resume goes on" in err
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    other = tmp_path / "other" / "snapshots"  # another run's folder inside --out stays
    other.mkdir(parents=True)
    (other.parent / "run.json").write_text("{}")
    assert main(["run", DAMBREAK, "--steps", "2", "--out", tmp_path, "--quiet", "--overwrite"]) == 0
    assert sorted(p.name for p in (tmp_path / "snapshots").iterdir()) == ["snap_00000.h5", "snap_00001.h5"]
    assert json.loads((tmp_path / "run.json").read_text())["steps"] == 2
    assert other.is_dir() and (other.parent / "run.json").is_file()
    assert main(["run", DAMBREAK, "--out", tmp_path, "--resume", "--overwrite"]) == 2
    assert "--resume and --overwrite" in capsys.readouterr().err


def test_a_run_that_fails_once_started_says_so_in_one_line_and_keeps_its_outputs(tmp_path, capsys, monkeypatch):
    from sph_core.solver import Solver

    monkeypatch.setattr(Solver, "non_finite", lambda self: 7 if self.steps >= 3 else 0)
    assert main(["run", DAMBREAK, "--out", tmp_path, "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("kolk: error: ") and "non-finite state" in err
    assert json.loads((tmp_path / "run.json").read_text())["status"].startswith("failed: SimulationError")
    assert (tmp_path / "timeseries.h5").is_file() and (tmp_path / "snapshots" / "snap_00000.h5").is_file()


def test_a_bug_is_one_line_naming_where_its_traceback_went(tmp_path, capsys, monkeypatch):
    from sph_core.output import RunWriter

    def broken(self, t, values):
        raise TypeError("made to fail")
    monkeypatch.setattr(RunWriter, "sample", broken)
    assert main(["run", DAMBREAK, "--out", tmp_path, "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "internal error, a bug in kolk: TypeError: made to fail" in err
    assert err.endswith(str(tmp_path / "run.log"))
    assert "Traceback (most recent call last)" in (tmp_path / "run.log").read_text()
    with pytest.raises(TypeError, match="made to fail"):
        main(["run", DAMBREAK, "--out", tmp_path / "debug", "--quiet", "--debug"])


def test_dry_run_estimates_without_running(tmp_path, capsys):
    assert main(["run", DAMBREAK, "--out", tmp_path / "o", "--dry-run", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["particles"] == 2078  # as built: tests/test_cli.py
    assert 10_000 < r["steps"] < 20_000 and r["dt"] == pytest.approx(6.6e-5, rel=0.01)  # eq. 17 at the start
    assert r["measured_particle_steps_per_s"] > 0 and r["wall_s_guess"] > 0 and r["problem"] is None
    assert not (tmp_path / "o").exists()
    assert main(["run", ROOT / "scenes" / "unberthing_2d.toml", "--dry-run", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["particles"] == 15_713 and r["macro_steps"] == 250


@pytest.mark.parametrize("args, why", [
    (["--dx", "2e-6"], "needs about"),  # 1.6e9 particles
    (["--until", "1500"], "would take about"),  # 2.3e7 steps
])
def test_a_run_beyond_the_machine_is_refused_with_its_estimate(args, why, tmp_path, capsys):
    assert main(["run", DAMBREAK, *args, "--out", tmp_path, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert why in err and "(estimate: " in err and "--force runs it all the same" in err
    assert not tmp_path.joinpath("run.log").exists()


@pytest.mark.parametrize("dim, open_top, outer", [(2, True, False), (2, True, True), (2, False, True),
                                                  (3, True, True), (3, False, False)])
def test_the_estimate_counts_a_tank_as_it_is_built(dim, open_top, outer):
    from types import SimpleNamespace

    from sph_core import geometry

    lo, hi, dx = [0.0] * dim, [1.0, 0.6, 0.5][:dim], 0.033
    block = SimpleNamespace(kind="tank", params={"min": lo, "max": hi, "layers": 3, "open_top": open_top,
                                                  "outer": outer})
    assert preflight.block_particles(block, dx, dim) == len(geometry.tank(lo, hi, dx, 3, open_top, outer))


# --- damaged scenes --------------------------------------------------------------------
FUZZED = [DAMBREAK, ROOT / "tests" / "data" / "ship_piston.toml", ROOT / "coupling" / "scenes" / "ship_damping.toml"]
VALUES = st.one_of(
    st.integers(min_value=-2 ** 64, max_value=2 ** 64).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["1e308", "-1e308", "5e-324", "0", "-0.0", "1e-300", "true", '""', '"."', '"time"', "[]",
                     "[1.0]", "[1.0, 2.0, 3.0, 4.0]", '["a"]', "{}", "{ a = 1 }", "2026-12-20"]),
    st.text(max_size=8).map(json.dumps),
)


def mutate(text: str, data) -> bytes:
    """One damage: a value replaced, a line dropped, bytes flipped or the text cut short."""
    lines = text.splitlines()
    values = [k for k, line in enumerate(lines) if "=" in line and not line.lstrip().startswith("#")]
    kind = data.draw(st.sampled_from(["value", "value", "value", "drop", "byte", "cut"]))
    if kind == "value":
        k = data.draw(st.sampled_from(values))
        lines[k] = lines[k].split("=", 1)[0] + "= " + data.draw(VALUES)
    elif kind == "drop":
        del lines[data.draw(st.sampled_from(values))]
    text = "\n".join(lines) + "\n"
    raw = text.encode()
    if kind == "byte":
        at = data.draw(st.integers(0, len(raw) - 1))
        raw = raw[:at] + bytes([data.draw(st.integers(0, 255))]) + raw[at + 1:]
    elif kind == "cut":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    return raw


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_a_damaged_scene_is_refused_in_one_line_or_runs(tmp_path_factory, data):
    source = data.draw(st.sampled_from(FUZZED))
    folder = tmp_path_factory.mktemp("fuzz")
    for extra in source.parent.glob("*.toml"):  # the SPH scenes a coupled one names, undamaged
        (folder / extra.name).write_bytes(extra.read_bytes())
    scene = folder / source.name
    scene.write_bytes(mutate(source.read_text(), data))
    before = sorted(p.name for p in folder.iterdir())
    out = folder / "out"
    t0 = time.monotonic()
    err = io.StringIO()
    memory, preflight.physical_memory = preflight.physical_memory, lambda: 3e8  # at most ~180k particles built
    try:
        with contextlib.redirect_stderr(err):
            code = main(["run", scene, "--out", out, "--steps", "3", "--quiet"])
    finally:
        preflight.physical_memory = memory
    message = err.getvalue()
    assert time.monotonic() - t0 < 60
    assert "Traceback" not in message and "internal error" not in message, message
    if code != 0:
        assert code in (1, 2) and len(message.strip().splitlines()) == 1 and message.startswith("kolk: error: ")
    assert sorted(p.name for p in folder.iterdir() if p.name != "out") == before
