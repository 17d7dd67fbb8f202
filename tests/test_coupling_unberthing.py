"""The unberthing scene (seed sec. 4.1) end to end at its own resolution for 0.3 s: the ship's jet
drives the thruster source, its sway the hull; scour monitors, snapshots and the report."""
from pathlib import Path

import numpy as np
import pytest

from coupling.cli import main
from coupling.cosim import cosim_from_dict, run_cosim
from coupling.report import report
from sph_core.monitors import Monitors
from sph_core.schema import read_toml

SCENES = Path(__file__).resolve().parents[1] / "scenes"


@pytest.fixture(scope="module")
def unberthing(tmp_path_factory):
    path = SCENES / "unberthing_2d.toml"
    data = read_toml(path)
    data["coupling"]["end_time"] = 0.3
    cosim = cosim_from_dict(data, str(path), path.parent)
    out = tmp_path_factory.mktemp("unberthing")
    series = run_cosim(cosim, out=out)
    return cosim, series, out


def test_only_the_named_components_are_built(unberthing):
    cosim, _, _ = unberthing
    assert sorted(cosim.components) == ["fluid", "ship"]


def test_tunnel_water_takes_the_ship_jet_velocity(unberthing):
    cosim, series, _ = unberthing
    solver = cosim.components["fluid"].solver
    p = solver.particles
    v_jet = series["ship.jet_velocity->fluid.tunnel.jet_velocity"]
    assert 0.0 < v_jet[-1] < 8.9  # ramping up to the rated v_T = 8.84 m/s (eq. 18)
    k = solver.jets.names.index("tunnel")
    shift = solver.walls.disp[solver.group_index("hull")]
    band = 0.5 * solver.jets.edge[k]  # the jet's full weight begins half its edge band inside the faces
    lo, hi = solver.jets.lower0[k] + shift + band, solver.jets.upper0[k] + shift - band
    assert band > 0.0
    core = (p.group < 0) & np.all((p.pos[:, :2] >= lo[:2]) & (p.pos[:, :2] <= hi[:2]), axis=1)
    assert core.sum() > 100
    # the jet blows towards the quay (-x); Gauss-Seidel: at the ship's speed after the step
    assert np.allclose(p.vel[core, 0], -v_jet[-1], rtol=1e-12)
    assert np.allclose(p.vel[core, 1], 0.0)


def test_hull_sways_with_the_ship(unberthing):
    cosim, series, _ = unberthing
    solver = cosim.components["fluid"].solver
    v = series["ship.velocity->fluid.hull.speed"]
    # Gauss-Seidel, inputs held: the hull moves with each step's new ship velocity
    assert solver.walls.disp[solver.group_index("hull"), 0] == pytest.approx(np.sum(v[1:]) * 0.1, rel=1e-9)
    # the ship accelerates, so the held end-of-step velocities are an upper sum of its own sway
    assert 0.0 < series["ship.displacement"][-1] < solver.walls.disp[solver.group_index("hull"), 0]


def test_scour_snapshots_and_report(unberthing, capsys):
    _, series, out = unberthing
    scour = series["fluid.scour_x0_5"]
    assert scour[0] == 0.0 and np.all(np.isfinite(scour))
    assert sorted(p.name for p in (out / "fluid" / "snapshots").iterdir())[:2] == ["snap_00000.h5", "snap_00001.h5"]
    r = report(out)
    assert (out / "report.png").stat().st_size > 10_000
    fluid = r["components"][0]
    assert fluid["folder"] == str(out / "fluid") and sorted(fluid["scour_probes"]) == ["scour_x0_5", "scour_x2", "scour_x5"]
    assert fluid["scour_probes"]["scour_x0_5"]["final_m"] == pytest.approx(scour[-1])
    assert (out / "fluid" / "bed" / "bed.h5").is_file() and (out / "fluid" / "velocity_final.png").is_file()
    assert r["cost"]["particles"] == 15_713 and r["cost"]["status"] == "finished"
    assert r["signals"]["fluid.scour_x0_5"]["unit"] == "m"
    assert r["signals"]["ship.thrust"]["end"][0] == pytest.approx(series["ship.thrust"][-1])
    assert main(["report", str(out), "--json"]) == 0
    assert '"fluid.scour_x0_5"' in capsys.readouterr().out.splitlines()[-1]


def test_bed_level_ignores_grains_thrown_up(unberthing):
    cosim, _, _ = unberthing
    solver = cosim.components["fluid"].solver
    monitors = Monitors(solver)
    spec = next(m for m in monitors.specs if m[0] == "scour_x2")
    level = monitors._level(spec)
    assert level == pytest.approx(0.0, abs=0.15)  # the bed top, z = 0
    p = solver.particles
    saved = p.pos.copy()
    sand = (p.group < 0) & (p.mat == solver.scene.material_index("sand"))
    try:
        grain = np.flatnonzero(sand & (np.abs(p.pos[:, 0] - 2.0) < 0.15))[0]
        p.pos[grain, 1] = 8.0  # one grain high up in the water above the point
        assert monitors._level(spec) == pytest.approx(level, abs=0.05)
        top = sand & (np.abs(p.pos[:, 0] - 2.0) < 1.0) & (p.pos[:, 1] > -0.6)
        p.pos[top, 0] += 20.0  # the top 0.6 m of the bed around the point carried away
        assert monitors.scene_values()["scour_x2"] == pytest.approx(0.6, abs=0.1)
    finally:
        p.pos[:] = saved
