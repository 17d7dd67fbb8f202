"""Checkpoints on disk (sph_core/checkpoint.py): a run restored from one goes on bit for bit as
the run that wrote it, on another thread count too, and a checkpoint of another scene is refused."""
import numba
import numpy as np
import pytest

from examples import granular_collapse
from sph_core.cases import louvain_dict
from sph_core.checkpoint import read_checkpoint, write_checkpoint
from sph_core.scene import scene_from_dict
from sph_core.schema import SceneError
from sph_core.solver import Solver


def test_a_restored_water_and_soil_run_goes_on_bit_for_bit_on_one_thread(tmp_path):
    scene = scene_from_dict(louvain_dict(0.02), "louvain")  # every soil effect: strain, mu*, c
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
    assert np.array_equal(a.mu_eff, b.mu_eff) and np.array_equal(a.conc, b.conc)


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
