"""`kolk sweep` on a local Dask cluster of 2 workers: variants equal the same `kolk run`s one by
one, a failing variant is reported while the others finish, a sweep started again skips what
finished and resumes what stopped, bad keys and values are refused before anything runs."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coupling.cli import main as kolk_main
from coupling.sweep.plan import PERTURB, plan_from_file, plan_from_options
from sph_core.particles import scene_particles
from sph_core.scene import load_scene
from test_coupled_runs import assert_same_outputs, outputs

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
DAMBREAK = ROOT / "scenes" / "dambreak_2d.toml"
UNBERTHING = ROOT / "scenes" / "unberthing_2d.toml"
SHORT = ["--until", "0.05"]  # 275 steps of 811 particles at dx = 6 mm
TWO = ["--workers", "2", "--threads-per-worker", "1"]


def main(argv) -> int:
    return kolk_main([str(a) for a in argv])


def kolk(argv, program: str = "sys.exit(main(sys.argv[1:]))") -> subprocess.CompletedProcess:
    """`kolk ARGV` in a fresh interpreter, as a user runs it: the Dask scheduler a sweep starts
    lives and ends there, not in the test process (dask/distributed#3555)."""
    program = f"import sys; from coupling.cli import main; {program}"
    return subprocess.run([sys.executable, "-c", program, *map(str, argv)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)


def sweep_json(out: Path) -> dict:
    return json.loads((out / "sweep.json").read_text())


def statuses(out: Path) -> dict:
    return {v["name"]: v["status"] for v in sweep_json(out)["variants"]}


def test_the_plan_is_the_product_or_the_pairing_and_a_sweep_file_says_the_same(tmp_path):
    plan = plan_from_options(UNBERTHING, ["components.ship.thruster_power=1e6,4e6", "fluid:scene.dx=0.8,0.4"], False, 1)
    assert [v.name for v in plan.variants] == ["thruster_power=1e+06,dx=0.8", "thruster_power=1e+06,dx=0.4",
                                               "thruster_power=4e+06,dx=0.8", "thruster_power=4e+06,dx=0.4"]
    zipped = plan_from_options(UNBERTHING, ["components.ship.thruster_power=1e6,4e6", "fluid:scene.dx=0.8,0.4"], True, 1)
    assert [v.values for v in zipped.variants] == [
        {"components.ship.thruster_power": 1e6, "fluid:scene.dx": 0.8},
        {"components.ship.thruster_power": 4e6, "fluid:scene.dx": 0.4}]
    file = tmp_path / "power.toml"
    file.write_text(f'[sweep]\nscene = "{UNBERTHING}"\nzip = true\n[sweep.set]\n'
                    '"components.ship.thruster_power" = [1e6, 4e6]\n"fluid:scene.dx" = [0.8, 0.4]\n')
    assert [(v.name, v.values) for v in plan_from_file(file).variants] == [(v.name, v.values) for v in zipped.variants]
    ensemble = plan_from_options(UNBERTHING, ["fluid:scene.dx=0.8"], False, 3)
    assert [v.name for v in ensemble.variants] == ["dx=0.8,m0", "dx=0.8,m1", "dx=0.8,m2"]
    assert ensemble.variants[0].extra == []  # member 0 is the plain run
    assert ensemble.variants[2].extra == [("fluid:scene.perturb", PERTURB), ("fluid:scene.perturb_seed", 2)]


def test_an_ensemble_member_starts_from_positions_perturbed_by_a_millionth_of_dx_seeded():
    scene = load_scene(DAMBREAK)
    base = scene_particles(scene)
    one = scene_particles(load_scene(DAMBREAK, [("scene.perturb", PERTURB), ("scene.perturb_seed", 1)]))
    again = scene_particles(load_scene(DAMBREAK, [("scene.perturb", PERTURB), ("scene.perturb_seed", 1)]))
    two = scene_particles(load_scene(DAMBREAK, [("scene.perturb", PERTURB), ("scene.perturb_seed", 2)]))
    fluid = base.group < 0
    moved = np.abs(one.pos - base.pos)
    assert np.array_equal(one.pos, again.pos) and not np.array_equal(one.pos, two.pos)
    assert moved[fluid].max() <= PERTURB * scene.dx and moved[fluid].max() > 0.5 * PERTURB * scene.dx
    assert np.array_equal(one.pos[~fluid], base.pos[~fluid])  # walls stay on their lattice


@pytest.mark.parametrize("argv, says", [
    (["--set", "blocks.nope.max=1,2"], "no single entry named 'nope'"),
    (["--set", "scene.dx=0.006,-1"], "variant dx=-1"),
    (["--set", "scene.dxx=1,2"], "scene.dxx = 1: unknown key"),
    (["--set", "scene.dx=0.006,0.005", "--set", "scene.end_time=1,2,3", "--zip"], "different numbers"),
    (["--set", "scene.dx=0.006,0.005", "--workers", "64"], "more than this machine's"),
    (["--set", "scene.dx=0.006,0.03"], "particle(s) outside"),  # walls past the domain: found by building
])
def test_a_bad_key_or_value_is_one_line_before_anything_runs(tmp_path, capsys, argv, says):
    out = tmp_path / "sweep"
    assert main(["sweep", DAMBREAK, *argv, *SHORT, "--out", out]) in (1, 2)
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_variants_equal_the_runs_one_by_one_and_a_failing_one_does_not_stop_the_rest(tmp_path):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "dx=0.005").write_text("a file where the variant's folder goes: its run fails")
    threads = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS")  # the workers' thread settings stay theirs
    done = kolk(["sweep", DAMBREAK, "--set", "scene.dx=0.006,0.0055,0.005", *SHORT, *TWO, "--out", out, "--json"],
                "import os; code = main(sys.argv[1:]); print({k: os.environ.get(k) for k in %r}); sys.exit(code)"
                % (threads,))
    assert done.returncode == 1, done.stderr  # a variant failed
    lines = done.stdout.strip().splitlines()
    assert lines[-1] == str({k: os.environ.get(k) for k in threads})
    summary = json.loads(lines[-2])
    assert summary["workers"] == 2 and summary["threads_per_worker"] == 1
    got = statuses(out)
    assert got["dx=0.006"] == got["dx=0.0055"] == "finished"
    assert got["dx=0.005"].startswith("failed: ") and "dx=0.005" in got["dx=0.005"]
    for name, dx in (("dx=0.006", "0.006"), ("dx=0.0055", "0.0055")):
        alone = tmp_path / f"alone-{dx}"
        assert main(["run", DAMBREAK, "--set", f"scene.dx={dx}", *SHORT, "--out", alone, "--quiet"]) == 0
        assert_same_outputs(out / name, alone)
    command = {v["name"]: v["command"] for v in sweep_json(out)["variants"]}["dx=0.006"]
    assert command[:2] == ["kolk", "run"] and "--set" in command and "scene.dx=0.006" in command


def test_a_sweep_started_again_skips_what_finished_and_resumes_what_stopped(tmp_path, capsys):
    """The coupled unberthing scene at dx = 0.8 m for 1 s: one variant finished by hand, one
    stopped after 3 macro steps; the sweep runs only the rest of the second."""
    out = tmp_path / "sweep"
    sets = ["--set", "components.ship.thruster_power=1e6,4e6", "--set", "fluid:scene.dx=0.8", "--until", "1"]
    assert main(["sweep", UNBERTHING, *sets, "--out", out, "--check", "--json"]) == 0
    commands = {v["name"]: v["command"] for v in json.loads(capsys.readouterr().out.strip().splitlines()[-1])["variants"]}
    low, high = "thruster_power=1e+06,dx=0.8", "thruster_power=4e+06,dx=0.8"
    assert main([*commands[low][1:], "--quiet"]) == 0
    assert main([*commands[high][1:], "--quiet", "--steps", "3"]) == 0
    finished = (out / low / "run.json").stat().st_mtime_ns
    done = kolk(["sweep", UNBERTHING, *sets, *TWO, "--out", out])
    assert done.returncode == 0, done.stderr
    assert "skipped" in done.stderr
    assert (out / low / "run.json").stat().st_mtime_ns == finished  # not run again
    resumed = json.loads((out / high / "run.json").read_text())
    assert resumed["status"] == "finished" and resumed["resumed_from"] == pytest.approx(0.3)
    through = tmp_path / "through"
    assert main([*commands[high][1:-2], "--out", through, "--quiet"]) == 0
    assert_same_outputs(out / high, through)
    assert set(statuses(out).values()) == {"finished"}
    before = outputs(out / high)
    assert main(["sweep", UNBERTHING, *sets, "--out", out]) == 0  # all finished: nothing runs
    assert outputs(out / high).keys() == before.keys()


def test_a_folder_holding_another_run_is_refused_and_kept(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.0055", *SHORT, "--out", out / "dx=0.006", "--quiet"]) == 0
    before = outputs(out / "dx=0.006")
    assert main(["sweep", DAMBREAK, "--set", "scene.dx=0.006,0.0055", *SHORT, "--out", out, "--check"]) == 2
    assert "holds a run of another scene or other values" in capsys.readouterr().err
    assert outputs(out / "dx=0.006").keys() == before.keys()


def test_kolk_run_does_not_load_dask():
    program = ("import sys; from coupling.cli import main; "
               f"main(['run', {str(DAMBREAK)!r}, '--set', 'scene.dx=0.006', '--dry-run']); "
               "print('distributed' in sys.modules, 'dask' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", program], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "False False"


def test_a_sweep_runs_on_the_cluster_a_scheduler_address_names(tmp_path):
    out = tmp_path / "sweep"
    done = kolk(["sweep", DAMBREAK, "--set", "scene.dx=0.006,0.0055", *SHORT, "--out", out, "--quiet"],
                "from distributed import LocalCluster\n"
                "if __name__ == '__main__':\n"
                "    with LocalCluster(n_workers=2, threads_per_worker=1, memory_limit=0, dashboard_address=':0') as c:\n"
                "        code = main([*sys.argv[1:], '--scheduler', c.scheduler_address])\n"
                "    sys.exit(code)")
    assert done.returncode == 0, done.stderr
    assert set(statuses(out).values()) == {"finished"}
    alone = tmp_path / "alone"
    assert main(["run", DAMBREAK, "--set", "scene.dx=0.0055", *SHORT, "--out", alone, "--quiet"]) == 0
    assert_same_outputs(out / "dx=0.0055", alone)
