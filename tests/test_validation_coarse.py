"""The validation cases at coarse resolutions: the same code paths as `kolk validate`,
with tolerances that still catch a wrong implementation."""

import numpy as np
import pytest

from coupling.validation import couette, dambreak, hydrostatic
from coupling.validation.common import reference_dir

try:
    reference_dir()
    HAVE_REFERENCE = True
except FileNotFoundError:
    HAVE_REFERENCE = False
needs_reference = pytest.mark.skipif(not HAVE_REFERENCE, reason="../shared/reference not found")


def test_hydrostatic_tank_holds_its_pressure(tmp_path):
    r = hydrostatic.run(dx=0.05, out=tmp_path, progress=False, end_time=0.6)
    assert abs(r["bottom_pressure_error"]) < 0.03
    assert r["max_speed_ratio"] < 0.01
    assert r["escaped"] == 0
    assert (tmp_path / "hydrostatic.png").stat().st_size > 10_000


@needs_reference
def test_dambreak_front_and_height_follow_martin_moyce(tmp_path):
    r = dambreak.run(out=tmp_path, progress=False, resolutions=(dambreak.A / 10,), end_time=0.35)
    run = r["runs"][0]
    # coarse (200 particles): the front runs ahead of the experiment, but within 25%;
    # a column that does not collapse, or collapses in free fall, misses by far more
    assert run["front_rms_rel"] < 0.25
    assert 0.0 < run["front_mean_rel"] < 0.25
    assert run["height_rms_rel"] < 0.25
    # the column only drains: the run's height falls from each of MM's marks to the next
    h = [m["H_sph"] for m in run["height_marks"]]
    assert len(h) == 15 and np.all(np.diff(h) < 0)


@needs_reference
def test_couette_rigid_rotation_has_no_spurious_shear(tmp_path):
    res = couette.run_case(10.0, 10.0, 0.05, tmp_path, False, 0.4)
    assert res["max_profile_error"] < 0.02
    # a wall group that did not turn, or shear from the walls, would be off by tens of percent
    assert res["max_angular_velocity_deviation"] < 0.08


def test_couette_sheared_case_follows_the_analytic_profile(tmp_path):
    res = couette.run_case(0.0, 10.0, 0.05, tmp_path, False, 0.4)
    rt, vn = res["_profile"]
    # the profile rises from the fixed inner to the moving outer wall
    assert np.all(np.diff(vn) > -0.02)
    assert vn[-1] > 0.9 and vn[0] < 0.4
    # R1 = 3 spacings: 0.019 here; with the Shepard-mean wall stress and no shifting the fluid
    # slips at the inner cylinder and misses by 0.08
    assert res["max_profile_error"] < 0.035 and res["profile_snapshots"] >= 10


def test_louvain_surges_below_ritter_and_erodes_the_bed(tmp_path):
    from coupling.validation import louvain

    r = louvain.run(dx=0.02, out=tmp_path, progress=False, end_time=0.25)
    for name in ("with_suspension", "without_suspension"):
        x = r[name]
        assert x["stable"] and x["times"] == [0.25]
        # the surge has left the dam (x = 1.0 m) but stays behind the dry-bed Ritter front
        assert 1.08 < x["front_m"][0] < r["ritter_front_m"][0]
        assert 0.0 < x["eroded_area_m2"][0] < 0.05 * 2.0 * 0.06
        assert x["density_deviation_max"] < 0.03 and x["min_z_m"] > 0.0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["louvain_front.png", "louvain_interfaces.png",
                                                            "louvain_phases.png"]
    assert (tmp_path / "with_suspension" / "snapshots" / "snap_00000.h5").is_file()


def test_louvain_counts_erosion_from_the_bed_as_built(tmp_path):
    """At dx = 0.014 m the 0.06 m bed is four layers, 0.056 m high: before the surge has moved
    any sand (t = 0.01 s) nearly nothing is eroded, where measured from H_s the missing 4 mm
    read as 2 m x 4 mm = 8e-3 m^2."""
    from coupling.validation import louvain

    x = louvain.run_case(True, 0.014, tmp_path, False, 0.01)
    assert x["bed_built_m"] == pytest.approx(0.056, abs=1e-9)
    assert x["stable"] and 0.0 <= x["eroded_area_m2"][0] < 5e-4
