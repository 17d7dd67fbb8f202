"""Checkpoints on disk (sph_core/checkpoint.py): a run restored from one goes on bit for bit as
the run that wrote it, on another thread count too (the solver, the sand column's collapse,
`kolk run --resume`), and a checkpoint of another scene is refused."""
import json
from dataclasses import replace
from pathlib import Path

import h5py
import numba
import numpy as np
import pytest

from coupling.validation import granular_collapse
from sph_core.cases import dambreak_dict, louvain_dict
from sph_core.checkpoint import read_checkpoint, write_checkpoint
from sph_core.output import read_timeseries
from sph_core.run import SimulationError, run_scene
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.mark.parametrize("skin", [0.0, 0.1])
def test_a_restored_water_and_soil_run_goes_on_bit_for_bit_on_one_thread(tmp_path, skin):
    """With a skin too: the restored run rebuilds the lists the saved one had, where it had them."""
    d = louvain_dict(0.02)  # every soil effect: strain, mu*, c
    d["scene"]["skin"] = skin
    scene = scene_from_dict(d, "louvain")
    a = Solver(scene)
    for _ in range(15):
        a.step()
    write_checkpoint(tmp_path / "c.h5", a, {"marks": [1.0, 2.5]})
    for _ in range(15):
        a.step()
    b = Solver(scene)
    records = read_checkpoint(tmp_path / "c.h5", b)
    assert b.steps == 15 and records["marks"].tolist() == [1.0, 2.5]
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        for _ in range(15):
            b.step()
    finally:
        numba.set_num_threads(threads)
    assert b.t == a.t and b.steps == a.steps
    for name in ("pos", "vel", "rho"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
    assert np.array_equal(a.fields.mu_eff, b.fields.mu_eff) and np.array_equal(a.fields.conc, b.fields.conc)


def test_a_checkpoint_of_another_scene_is_refused(tmp_path):
    write_checkpoint(tmp_path / "c.h5", Solver(scene_from_dict(louvain_dict(0.02), "louvain")), {})
    other = Solver(scene_from_dict(louvain_dict(0.025), "louvain"))
    with pytest.raises(SceneError, match="c.h5: checkpoint of another scene"):
        read_checkpoint(tmp_path / "c.h5", other)
    # the end time is not part of the scene's identity: a stopped run may be taken further
    longer = Solver(scene_from_dict(louvain_dict(0.02, end_time=5.0), "louvain"))
    read_checkpoint(tmp_path / "c.h5", longer)


def test_a_collapse_stopped_and_started_again_ends_as_one_that_ran_through(tmp_path):
    def scene(end):
        return scene_from_dict(granular_collapse.scene_dict(0.01, True, end), "collapse")

    through = granular_collapse.collapse(scene(0.04), 0.04, True, False)
    path = tmp_path / "collapse.h5"
    first = granular_collapse.collapse(scene(0.02), 0.02, True, False, checkpoint=path, checkpoint_every_s=0.0)
    again = granular_collapse.collapse(scene(0.04), 0.04, True, False, checkpoint=path)
    assert again["solver"].steps == through["solver"].steps > first["solver"].steps
    assert np.array_equal(again["times"], through["times"]) and np.array_equal(again["front"], through["front"])
    assert np.array_equal(again["pos"], through["pos"])
    assert again["wall_s"] > first["wall_s"]


def dambreak_scene(end_time: float):
    d = dambreak_dict(0.02, {"gravity": {}, "viscosity": {}, "xsph": {}}, end_time)
    d["output"] = {"snapshot_interval": 0.02, "monitor_interval": 0.01, "vtk": True}
    d["monitors"] = [{"name": "front", "kind": "extent", "material": "water", "axis": 0}]
    return scene_from_dict(d, "dambreak")


def test_kolk_run_resumed_from_its_checkpoint_writes_what_one_run_through_writes(tmp_path):
    through = run_scene(dambreak_scene(0.1), tmp_path / "through", progress=False)
    run_scene(dambreak_scene(0.04), tmp_path / "split", progress=False)
    again = run_scene(dambreak_scene(0.1), tmp_path / "split", progress=False, resume=True)
    assert again["resumed_from"] == 0.04 and again["steps"] < through["steps"]
    a, b = (read_timeseries(tmp_path / d / "timeseries.h5") for d in ("through", "split"))
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    snaps = sorted((tmp_path / "split" / "snapshots").glob("*.h5"))
    assert [f.name for f in snaps] == [f.name for f in sorted((tmp_path / "through" / "snapshots").glob("*.h5"))]
    with h5py.File(snaps[-1]) as f, h5py.File(tmp_path / "through" / "snapshots" / snaps[-1].name) as g:
        assert f.attrs["time"] == g.attrs["time"] == 0.1
        assert np.array_equal(f["position"][()], g["position"][()])
    assert "resumed from" in (tmp_path / "split" / "run.log").read_text()
    pvd = [(tmp_path / d / "particles.pvd").read_text() for d in ("through", "split")]
    assert pvd[0] == pvd[1] and pvd[0].count("<DataSet") == 6


def test_a_run_stopped_between_outputs_goes_on_bit_for_bit(tmp_path):
    """A signal's stop lands between output times: the checkpoint is written there."""
    from sph_core.interrupt import Interrupted

    through = run_scene(dambreak_scene(0.1), tmp_path / "through", progress=False)
    calls = iter(range(10 ** 6))
    with pytest.raises(Interrupted) as stopped:
        run_scene(dambreak_scene(0.1), tmp_path / "split", progress=False, stop=lambda: next(calls) >= 150)
    summary = json.loads((tmp_path / "split" / "run.json").read_text())
    assert 0.0 < stopped.value.t < 0.1 and summary["status"] == f"interrupted at t = {stopped.value.t:.6g} s"
    again = run_scene(dambreak_scene(0.1), tmp_path / "split", progress=False, resume=True)
    assert again["resumed_from"] == stopped.value.t and again["steps"] + summary["steps"] == through["steps"]
    a, b = (read_timeseries(tmp_path / d / "timeseries.h5") for d in ("through", "split"))
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    with h5py.File(tmp_path / "split" / "snapshots" / "snap_00005.h5") as f, \
            h5py.File(tmp_path / "through" / "snapshots" / "snap_00005.h5") as g:
        assert np.array_equal(f["position"][()], g["position"][()])


def test_the_scenes_checkpoint_interval_adds_checkpoints_between_snapshots(tmp_path, monkeypatch):
    import sph_core.run

    written = []
    monkeypatch.setattr(sph_core.run, "write_checkpoint", lambda path, solver, records: written.append(solver.t))
    run_scene(dambreak_scene(0.1), tmp_path / "a", progress=False)
    assert written == pytest.approx([0.02, 0.04, 0.06, 0.08, 0.1])  # at the snapshots
    written.clear()
    scene = dambreak_scene(0.1)
    run_scene(replace(scene, checkpoint_every=1e-9), tmp_path / "b", progress=False)
    assert written == pytest.approx([0.01 * k for k in range(1, 11)])  # at every monitor sample too


def test_resume_without_a_checkpoint_is_an_error(tmp_path, capsys):
    from coupling.cli import main

    assert main(["run", str(SCENES / "dambreak_2d.toml"), "--out", str(tmp_path), "--resume"]) == 2
    assert f"{tmp_path}: --resume: no checkpoint.h5 there" in capsys.readouterr().err
    coupled = SCENES.parent / "tests" / "data" / "ship_piston.toml"
    assert main(["run", str(coupled), "--out", str(tmp_path), "--resume"]) == 2
    assert f"{tmp_path}: --resume: no checkpoint.h5 there" in capsys.readouterr().err


def test_a_truncated_checkpoint_is_one_line(tmp_path, capsys):
    from coupling.cli import main

    scene = SCENES / "dambreak_2d.toml"
    assert main(["run", str(scene), "--out", str(tmp_path), "--steps", "2", "--quiet"]) == 0
    path = tmp_path / "checkpoint.h5"
    path.write_bytes(path.read_bytes()[:3000])
    assert main(["run", str(scene), "--out", str(tmp_path), "--resume", "--quiet"]) == 1
    assert f"{path}: not a readable checkpoint (truncated or damaged?)" in capsys.readouterr().err


def test_a_state_without_list_positions_gets_lists_built_at_its_own_positions(tmp_path):
    """A checkpoint written before the skin existed has no pos_built: the restored solver must
    list the neighbours of the restored positions, not of the positions it was built at."""
    d = louvain_dict(0.02)
    d["scene"]["skin"] = 0.1
    a = Solver(scene_from_dict(d, "louvain"))
    a.advance_to(0.02)
    state = a.save_state()
    del state["pos_built"], state["last_reorder"]
    b = Solver(scene_from_dict(d, "louvain"))
    b.restore_state(state)
    assert np.array_equal(b.neighbours.pos_built, b.particles.pos)


def test_a_run_whose_state_turns_non_finite_stops_and_keeps_what_it_wrote(tmp_path):
    """A NaN position is caught even where the velocity stays finite (a jet source sets it;
    the kinetic energy, checked before, missed it); the run stops at the next output, says
    how many particles, and keeps its outputs."""
    scene = scene_from_dict(dambreak_dict(0.02, {"gravity": {}, "viscosity": {}, "xsph": {}}, 0.02),
                            "dambreak")
    solver = Solver(scene)
    assert solver.non_finite() == 0
    k = int(np.flatnonzero(solver.particles.movable)[0])
    solver.particles.pos[k] = np.nan
    assert solver.non_finite() == 1 and np.isfinite(solver.particles.vel).all()
    with pytest.raises(SimulationError, match=r"dambreak: non-finite state at t = .*: \d+ particles"):
        run_scene(scene, tmp_path, progress=False, solver=solver)
    summary = json.loads((tmp_path / "run.json").read_text())
    assert summary["status"].startswith("failed: SimulationError: ")
    assert (tmp_path / "timeseries.h5").exists()
