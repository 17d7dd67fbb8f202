"""Runs over several MPI ranks (mpiexec from the venv's MPICH wheel) give what one rank gives:
the same particles to round-off, the same output files, and checkpoints that resume on any
number of ranks."""
import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from sph_core import distributed
from sph_core.schema import UsageError

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}  # ranks x threads <= cores here
SCENE = ROOT / "scenes/dambreak_2d.toml"
NARROW = """
[scene]
name = "small"
dim = 2
dx = 0.05
support = 3.0
end_time = 0.01
[domain]
min = [0.0, 0.0]
max = [0.3, 0.3]
[[materials]]
name = "water"
rho0 = 1000.0
[[blocks]]
name = "water"
kind = "box"
material = "water"
min = [0.05, 0.05]
max = [0.25, 0.25]
[effects.gravity]
"""


def mpiexec(ranks: int, *args, timeout=600) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN / "mpiexec"), "-n", str(ranks), *map(str, args)], env=ENV, cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def kolk(ranks: int, *args) -> subprocess.CompletedProcess:
    cmd = [str(BIN / "kolk"), "run", *map(str, args), "--quiet", "--threads", "1"]
    if ranks == 1:
        return subprocess.run(cmd, env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=600)
    return mpiexec(ranks, *cmd)


def cases(ranks: int, steps: int, *names) -> list[dict]:
    r = mpiexec(ranks, sys.executable, ROOT / "tests/mpi_cases.py", steps, *names)
    assert r.returncode == 0, r.stderr[-3000:]
    return [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]


def assert_same(c: dict) -> None:
    assert c["same_ids"], c
    assert c["t_ranks"] == pytest.approx(c["t"], rel=1e-12), c
    assert c["pos"] < 1e-9 and c["vel"] < 1e-7 and c["rho_rel"] < 1e-9, c
    assert c["force_rel"] < 1e-9, c
    assert max(c["monitors_rel"].values()) < 1e-9, c  # energy, extents, pressures, scour levels
    assert c["ghosts"] > 0, c  # the ranks did exchange particles


def test_two_ranks_step_as_one_every_effect_walls_moving_and_a_source():
    """200 steps: the 2D dam break, Louvain (water on sand, all soil effects), a 3D dam break, the
    harbour section with its hull moving and its thruster jet on, the dam break with a skin,
    Couette case 2 (turning walls, shifting, extrapolated wall stress)."""
    names = ["dambreak2d", "louvain", "dambreak3d", "harbour", "skin", "couette"]
    got = cases(2, 200, *names)
    assert [c["case"] for c in got] == names
    for c in got:
        assert_same(c)


def test_three_ranks_step_as_one():
    got = cases(3, 200, "dambreak2d", "louvain", "dambreak3d", "harbour", "rebalanced")
    for c in got:
        assert_same(c)
    assert got[-1]["rebalances"] >= 5  # new boxes every 20 steps, particles migrating to them


def snapshot(out: Path, k: int) -> dict:
    with h5py.File(out / "snapshots" / f"snap_{k:05d}.h5") as f:
        return {name: np.asarray(f[name]) for name in f} | {"attrs": dict(f.attrs)}


def series(out: Path) -> dict:
    with h5py.File(out / "timeseries.h5") as f:
        return {name: np.asarray(f[name]) for name in f}


def assert_same_outputs(a: Path, b: Path) -> None:
    sa, sb = snapshot(a, 1), snapshot(b, 1)
    assert sa["attrs"]["step"] == sb["attrs"]["step"]
    assert set(sa) == set(sb)
    for name in ("position", "velocity"):
        np.testing.assert_allclose(sb[name], sa[name], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sb["density"], sa["density"], rtol=1e-9)
    for name in ("material", "wall_group", "mass", "phase"):
        np.testing.assert_array_equal(sb[name], sa[name])
    ta, tb = series(a), series(b)
    assert set(ta) == set(tb)
    for name in ta:
        np.testing.assert_allclose(tb[name], ta[name], rtol=1e-9, atol=1e-12, equal_nan=True)


def test_kolk_run_on_two_ranks_writes_what_one_rank_writes_and_resumes_on_either(tmp_path):
    until = ["--until", "0.03"]
    one, two = tmp_path / "one", tmp_path / "two"
    r = kolk(1, SCENE, *until, "--out", one)
    assert r.returncode == 0, r.stderr
    r = kolk(2, SCENE, *until, "--out", two, "--json")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.strip().splitlines()) == 1  # rank 0 alone prints
    summary = json.loads(r.stdout)
    assert summary["ranks"] == 2 and summary["particles"] == 2078 and min(summary["ghosts_by_rank"]) > 0
    assert_same_outputs(one, two)
    log = (two / "run.log").read_text()
    assert "on 2 MPI ranks" in log

    for first, then in ((2, 1), (1, 2)):  # stop after 150 steps, go on with the other rank count
        out = tmp_path / f"{first}to{then}"
        r = kolk(first, SCENE, *until, "--out", out, "--steps", 150)
        assert r.returncode == 0 and "stopped" in r.stdout, r.stderr
        r = kolk(then, SCENE, *until, "--out", out, "--resume")
        assert r.returncode == 0 and "finished" in r.stdout, r.stderr
        assert_same_outputs(one, out)


def test_too_many_ranks_for_the_domain_is_one_line_from_rank_0(tmp_path):
    scene = tmp_path / "small.toml"  # 4 x 4 particles, h = 0.15 m: a third of them is 0.125 m across
    scene.write_text(NARROW)
    r = kolk(3, scene, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "narrower than the kernel's reach" in lines[0] and "fewer ranks" in lines[0], lines


def test_a_bench_on_two_ranks_counts_the_particles_and_list_entries_of_one():
    """Each rank counts only what it owns (its ghosts have no lists), summed over the ranks."""
    args = [BIN / "kolk", "bench", "--particles", "3000", "--steps", "5", "--threads", "1", "--json"]
    one = subprocess.run(list(map(str, args)), env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=600)
    two = mpiexec(2, *args)
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    a, b = (json.loads(r.stdout.strip().splitlines()[-1]) for r in (one, two))
    assert b["ranks"] == 2 and (b["particles"], b["fluid_particles"]) == (a["particles"], a["fluid_particles"])
    assert 0 < a["fluid_particles"] < a["particles"]
    assert b["entries_per_particle"] == pytest.approx(a["entries_per_particle"], rel=1e-3)


def test_other_commands_and_a_dry_run_are_refused_on_several_ranks(tmp_path):
    r = mpiexec(2, BIN / "kolk", "validate", "hydrostatic")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "only `kolk run` and `kolk bench`" in r.stderr, r.stderr
    r = mpiexec(2, BIN / "kolk", "bench", "--profile")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "run on one process" in r.stderr, r.stderr
    r = kolk(2, SCENE, "--out", tmp_path / "d", "--dry-run")
    assert r.returncode == 2 and "--dry-run estimates on one process" in r.stderr, r.stderr


def test_ranks_without_mpi4py_are_told_how_to_install_it(monkeypatch):
    monkeypatch.setenv("PMI_SIZE", "2")
    monkeypatch.setitem(sys.modules, "mpi4py", None)  # import mpi4py fails
    with pytest.raises(UsageError, match=r"kolk\[mpi\]"):
        distributed.world()
    monkeypatch.delenv("PMI_SIZE")
    assert distributed.world() is None  # no launcher: one rank, mpi4py never imported


def coupled_scene(tmp_path: Path) -> Path:
    """scenes/unberthing_2d.toml with its ship swapped for the ship's FMU (built here)."""
    from ship_dynamics.fmu_export import export_ship_fmu

    fmu = export_ship_fmu(tmp_path / "ship.fmu")
    text = (ROOT / "scenes/unberthing_2d.toml").read_text()
    text = text.replace('type = "ship"', f'type = "fmu"\npath = "{fmu}"\n[components.ship.parameters]')
    text = text.replace('scene = "unberthing/harbour_2d.toml"',
                        f'scene = "{ROOT / "scenes/unberthing/harbour_2d.toml"}"')
    path = tmp_path / "unberthing_fmu.toml"
    path.write_text(text)
    return path


def assert_same_coupled(a: Path, b: Path) -> None:
    ta, tb = series(a), series(b)
    assert set(ta) == set(tb) and ta["time"].size == tb["time"].size
    for name in ta:
        scale = max(float(np.abs(ta[name]).max()), 1e-12)
        np.testing.assert_allclose(tb[name], ta[name], rtol=0, atol=1e-7 * scale, err_msg=name)
    last = sorted((a / "fluid" / "snapshots").glob("*.h5"))[-1].name
    with h5py.File(a / "fluid" / "snapshots" / last) as fa, h5py.File(b / "fluid" / "snapshots" / last) as fb:
        assert fa.attrs["time"] == fb.attrs["time"]
        np.testing.assert_allclose(np.asarray(fb["position"]), np.asarray(fa["position"]), rtol=0, atol=1e-9)


def test_a_coupled_run_with_an_fmu_ship_on_two_ranks_is_the_one_rank_run_and_resumes_on_one(tmp_path):
    """The SPH component over both ranks, the FMU ship on rank 0, its signals sent to both."""
    scene = coupled_scene(tmp_path)
    opts = ["--dx", "0.8", "--until", "1.0"]
    one, two, resumed = tmp_path / "one", tmp_path / "two", tmp_path / "resumed"
    r = kolk(1, scene, *opts, "--out", one)
    assert r.returncode == 0, r.stderr
    r = kolk(2, scene, *opts, "--out", two, "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["ranks"] == 2 and summary["status"] == "finished"
    assert_same_coupled(one, two)
    r = kolk(2, scene, *opts, "--out", resumed, "--steps", "4")
    assert r.returncode == 0 and "stopped" in r.stdout, r.stderr
    r = kolk(1, scene, *opts, "--out", resumed, "--resume")
    assert r.returncode == 0 and "finished" in r.stdout, r.stderr
    assert_same_coupled(one, resumed)
