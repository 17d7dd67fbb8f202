"""Coupled runs through `kolk run` (the unberthing scene at dx = 0.8 m, 1,324 particles): every
option honoured or refused in one line, checkpoints that resume bit for bit, a clean stop on
SIGINT / SIGTERM and no damage from a SIGKILL anywhere."""
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from coupling.cli import main as kolk_main

ROOT = Path(__file__).resolve().parents[1]
UNBERTHING = ROOT / "scenes" / "unberthing_2d.toml"
COARSE = ["--dx", "0.8"]


def main(argv) -> int:
    return kolk_main([str(a) for a in argv])


def kolk(*args) -> list[str]:
    return [str(Path(sys.executable).parent / "kolk"), *map(str, args)]


def contents(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        data = {}
        f.visititems(lambda k, x: data.update({k: x[()]}) if isinstance(x, h5py.Dataset) else None)
        return data | {f"@{k}": v for k, v in f.attrs.items()}


def outputs(out: Path) -> dict:
    """Every HDF5 output of a run folder but its checkpoint, by relative path, with its contents."""
    return {str(p.relative_to(out)): contents(p) for p in sorted(out.rglob("*.h5")) if p.name != "checkpoint.h5"}


def assert_same_outputs(a: Path, b: Path) -> None:
    x, y = outputs(a), outputs(b)
    assert list(x) == list(y)
    for name in x:
        assert x[name].keys() == y[name].keys(), name
        for key in x[name]:
            u, v = x[name][key], y[name][key]
            assert np.array_equal(u, v, equal_nan=np.asarray(u).dtype.kind == "f"), (name, key)


def run_json(out: Path) -> dict:
    return json.loads((out / "run.json").read_text())


@pytest.fixture(scope="module")
def through(tmp_path_factory):
    """The coarse unberthing run to t = 1 s in one go."""
    out = tmp_path_factory.mktemp("through")
    assert main(["run", UNBERTHING, *COARSE, "--until", "1", "--out", out, "--quiet"]) == 0
    return out


# --- options -------------------------------------------------------------------------------
def test_until_dx_steps_and_json_apply_to_a_coupled_scene(through, tmp_path, capsys):
    s = run_json(through)
    assert s["sim_time"] == 1.0 and s["macro_steps"] == 10 and s["status"] == "finished"
    assert s["particles"] == 1324  # at dx = 0.8 m (15,713 at the scene's 0.2 m)
    capsys.readouterr()
    assert main(["run", UNBERTHING, *COARSE, "--until", "1", "--steps", "3", "--out", tmp_path, "--json",
                 "--quiet"]) == 0
    last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert last["macro_steps"] == 3 and last["sim_time"] == pytest.approx(0.3)
    assert last["status"].startswith("stopped at t = 0.3 s after 3 macro steps")


def test_vtk_and_threads_apply_to_the_sph_component(tmp_path):
    assert main(["run", UNBERTHING, *COARSE, "--until", "0.2", "--out", tmp_path, "--vtk", "--threads", "1",
                 "--quiet"]) == 0
    assert (tmp_path / "fluid" / "particles.pvd").is_file() and len(list((tmp_path / "fluid" / "vtk").glob("*.vtp"))) == 2
    assert "numba threads 1" in (tmp_path / "run.log").read_text()


def test_quiet_drops_the_progress_bar(tmp_path, capsys):
    main(["run", UNBERTHING, *COARSE, "--until", "0.2", "--out", tmp_path / "a"])
    assert "0.2/0.2 s" in capsys.readouterr().err
    main(["run", UNBERTHING, *COARSE, "--until", "0.2", "--out", tmp_path / "b", "--quiet"])
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("args, message", [
    (["--until", "0.25"], "--until = 0.25: must be start_time = 0 s plus a whole number of macro steps of 0.1 s"),
    (["--dx", "water=0.4"], "--dx = water=0.4: no SPH component 'water' (SPH components: fluid)"),
    (["--dx", "ship=0.4"], "--dx = ship=0.4: no SPH component 'ship'"),
    (["--threads", "0"], "--threads = 0: must be between 1 and"),
    (["--steps", "0"], "--steps = 0: must be >= 1"),
])
def test_an_option_that_cannot_apply_is_one_line(args, message, tmp_path, capsys):
    assert main(["run", UNBERTHING, *args, "--out", tmp_path, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run.json").exists()


def test_options_a_scene_without_sph_cannot_take_are_refused(tmp_path, capsys):
    scene = ROOT / "coupling" / "scenes" / "ship_damping.toml"
    for args, message in ((["--dx", "0.4"], "--dx: the scene has no SPH component"),
                          (["--vtk"], "--vtk: the scene has no SPH component")):
        assert main(["run", scene, *args, "--out", tmp_path, "--quiet"]) == 2
        assert message in capsys.readouterr().err


def test_a_plain_scene_has_one_spacing(tmp_path, capsys):
    assert main(["run", ROOT / "scenes" / "dambreak_2d.toml", "--dx", "fluid=0.1", "--out", tmp_path]) == 2
    assert "a plain scene has one spacing" in capsys.readouterr().err


# --- checkpoints and exact resume ----------------------------------------------------------
def test_a_coupled_run_stopped_and_resumed_writes_what_one_run_through_writes(through, tmp_path):
    split = tmp_path / "split"
    assert main(["run", UNBERTHING, *COARSE, "--until", "1", "--steps", "4", "--out", split, "--quiet"]) == 0
    with h5py.File(split / "checkpoint.h5") as f:
        assert f["master/n"][()] == 4 and "components/fluid/solver/pos" in f and "components/ship/pickled_state" in f
    assert main(["run", UNBERTHING, *COARSE, "--until", "1", "--out", split, "--quiet", "--resume"]) == 0
    s = run_json(split)
    assert s["resumed_from"] == pytest.approx(0.4) and s["status"] == "finished" and s["macro_steps"] == 6
    assert 0 < s["steps"] < run_json(through)["steps"]  # this run's SPH steps only
    assert_same_outputs(through, split)
    log = (split / "run.log").read_text()
    assert log.count("command:") == 2 and "resumed from" in log


def test_resume_refuses_another_scene_and_a_plain_checkpoint(through, tmp_path, capsys):
    copy = shutil.copytree(through, tmp_path / "copy")
    assert main(["run", UNBERTHING, "--dx", "0.4", "--until", "1", "--out", copy, "--resume", "--quiet"]) == 1
    assert "checkpoint of another coupled scene" in capsys.readouterr().err
    assert_same_outputs(through, copy)  # the refused run wrote nothing over the kept one
    plain = tmp_path / "plain"
    assert main(["run", ROOT / "scenes" / "dambreak_2d.toml", "--steps", "2", "--out", plain, "--quiet"]) == 0
    assert main(["run", UNBERTHING, *COARSE, "--out", plain, "--resume", "--quiet"]) == 1
    assert "checkpoint of a plain SPH run" in capsys.readouterr().err


# --- signals -------------------------------------------------------------------------------
def wait_for(path: Path, text: str | None, process, timeout: float = 120.0) -> None:
    """Until `path` exists (and holds `text`)."""
    end = time.monotonic() + timeout
    while not (path.is_file() and (text is None or text in path.read_text())):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < end, f"no {text!r} in {path}"
        time.sleep(0.05)


@pytest.mark.parametrize("scene, args, sig, started", [
    (UNBERTHING, COARSE, signal.SIGINT, ("checkpoint.h5", None)),  # written after the first macro step
    (ROOT / "scenes" / "dambreak_2d.toml", [], signal.SIGTERM, ("run.log", "built ")),
])
def test_a_signal_stops_at_a_step_with_a_checkpoint_and_says_how_to_resume(scene, args, sig, started, tmp_path):
    run = subprocess.Popen(kolk("run", scene, *args, "--until", "300", "--out", tmp_path, "--quiet", "--json"),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_signals)
    wait_for(tmp_path / started[0], started[1], run)
    time.sleep(0.3)
    run.send_signal(sig)
    out, err = run.communicate(timeout=120)
    assert run.returncode == 128 + sig
    status = run_json(tmp_path)["status"]
    assert status.startswith("interrupted at t = ") and json.loads(out.splitlines()[-1])["status"] == status
    assert status in (tmp_path / "run.log").read_text()
    assert len(err.strip().splitlines()) == 1 and err.strip().endswith("--resume")
    t = float(status.split("= ")[1].split(" s")[0])
    with h5py.File(tmp_path / "checkpoint.h5") as f:  # the checkpoint holds the state at that time
        saved = f["master/n"][()] * 0.1 if "master/n" in f else f["state/t"][()]
    assert saved == pytest.approx(t, rel=1e-5)  # the status prints 6 digits


def default_signals() -> None:
    """SIGINT and SIGTERM at their defaults: a suite started in the background by a shell
    without job control inherits SIGINT ignored, and a run keeps an ignored signal ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def test_a_second_signal_acts_at_once():
    from sph_core.interrupt import StopRequest

    before = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in an interactive session
    main_thread = threading.main_thread().ident  # to it: os.kill may reach another thread late on a busy machine
    try:
        with StopRequest() as stop:
            assert not stop()
            signal.pthread_kill(main_thread, signal.SIGINT)
            time.sleep(0.01)
            assert stop() and stop.signum == signal.SIGINT  # the first one only asks
            with pytest.raises(KeyboardInterrupt):
                signal.pthread_kill(main_thread, signal.SIGINT)
                time.sleep(0.01)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


# --- SIGKILL anywhere ----------------------------------------------------------------------
KILLER = """
import os, signal, sys
import sph_core.atomic as atomic
what, at = sys.argv[1], int(sys.argv[2])
calls = {"step": 0, "snap": 0, "checkpoint": 0}

def count(kind):
    calls[kind] += 1
    return what == kind and calls[kind] == at

write = atomic.atomic_path_write
def killed_in_write(path, writer):
    kind = "checkpoint" if path.name == "checkpoint.h5" else "snap" if path.name.startswith("snap_") else None
    if kind is None or not count(kind):
        return write(path, writer)
    def half(tmp):
        writer(tmp)
        with open(tmp, "r+b") as f:  # as if the write were under way
            f.truncate(os.path.getsize(tmp) // 2)
        os.kill(os.getpid(), signal.SIGKILL)
    write(path, half)
atomic.atomic_path_write = killed_in_write  # before the writers import it

from sph_core.solver import Solver
step = Solver.step
def counted_step(self, *a, **k):
    if count("step"):
        os.kill(os.getpid(), signal.SIGKILL)
    return step(self, *a, **k)
Solver.step = counted_step
from coupling.cli import main
sys.exit(main(sys.argv[3:]))
"""


def test_a_run_killed_anywhere_resumes_to_what_one_run_through_writes(through, tmp_path):
    rng = random.Random(23)
    out = tmp_path / "killed"
    args = ["run", str(UNBERTHING), *COARSE, "--until", "1", "--out", str(out), "--quiet", "--checkpoint-every", "1ms"]
    # 10 macro steps of 45 SPH steps, a checkpoint after each (and two snapshots: start and end):
    # killed in macro step 2 to 6, then in one of the next 3 checkpoints, then in the end's snapshot
    kills = [("step", rng.randint(100, 300)), ("checkpoint", rng.randint(1, 3)), ("snap", 1)]
    for n, (what, at) in enumerate(kills):
        resume = ["--resume"] if n else []
        run = subprocess.run([sys.executable, "-c", KILLER, what, str(at), *args, *resume], capture_output=True,
                             text=True, timeout=300)
        assert run.returncode == -signal.SIGKILL, (what, run.stderr)
        for p in out.rglob("*.h5"):
            if not p.name.startswith("."):  # a temporary file, removed when the run goes on
                contents(p)  # every output file still opens and reads in full
    assert main([*args, "--resume"]) == 0
    assert_same_outputs(through, out)
    assert not list(out.rglob(".*.tmp*"))


def test_a_resume_refused_by_a_changed_sph_scene_leaves_the_run_as_it_was(tmp_path, capsys):
    scenes = tmp_path / "scenes"
    shutil.copytree(ROOT / "scenes" / "unberthing", scenes / "unberthing")
    shutil.copy(UNBERTHING, scenes)
    out = tmp_path / "out"
    args = ["run", scenes / UNBERTHING.name, *COARSE, "--until", "1", "--out", out, "--quiet"]
    assert main([*args, "--steps", "2"]) == 0
    kept = outputs(out)
    harbour = scenes / "unberthing" / "harbour_2d.toml"
    harbour.write_text(harbour.read_text().replace("viscosity = 1.0e-3", "viscosity = 2.0e-3", 1))
    assert main([*args, "--resume"]) == 1
    assert "checkpoint of another scene" in capsys.readouterr().err
    again = outputs(out)
    assert kept.keys() == again.keys() and all(
        np.array_equal(kept[f][k], again[f][k], equal_nan=True) for f in kept for k in kept[f]
        if np.asarray(kept[f][k]).dtype.kind in "fiu")
