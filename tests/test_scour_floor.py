"""A scour probe whose bed is eroded down to the fixed floor reads the depth to the floor (bed at
the start minus the floor's top, half a spacing below the lowest soil particles), not nan, and
the report says it was eroded to the floor, for new runs and for old ones that wrote nan there."""
import json
import math

import numpy as np
import pytest

from coupling.report import _peak, describe, report
from coupling.report.series import summary
from sph_core.cases import louvain_dict
from sph_core.monitors import Monitors
from sph_core.output import write_h5
from sph_core.scene import scene_from_dict
from sph_core.solver import Solver
from tests.test_levels import DX, lattice, write_sand_snapshots


def test_scour_down_to_the_floor_reads_the_depth_to_the_floor():
    """The Louvain bed (0.06 m of sand on the tank's floor, z = 0; dx = 0.02 m): its sand around
    the probe turned to water layer by layer, down to the floor."""
    dx = 0.02
    d = louvain_dict(dx)
    d["monitors"] = [{"name": "scour", "kind": "scour", "material": "sand", "point": [1.5]},
                     {"name": "bed", "kind": "bed", "material": "sand", "point": [1.5]},
                     {"name": "beyond", "kind": "bed", "material": "sand", "point": [3.0]}]  # no soil there
    solver = Solver(scene_from_dict(d, "louvain_floor"))
    monitors = Monitors(solver)
    p = solver.particles
    water, sand = (solver.scene.material_index(m) for m in ("water", "sand"))
    over = (p.group < 0) & (p.mat == sand) & (np.abs(p.pos[:, 0] - 1.5) < 0.2)
    assert monitors.bed0["scour"] == pytest.approx(0.06, abs=0.1 * dx)
    assert monitors.floor[sand] == pytest.approx(0.0, abs=1e-12)  # lowest centres at dx / 2
    p.mat[over & (p.pos[:, 1] > 0.04)] = water  # the top row gone: a bed still stands
    assert monitors.scene_values()["scour"] == pytest.approx(dx, abs=0.25 * dx)
    p.mat[over] = water  # all of it: eroded down to the floor
    assert math.isnan(monitors._column(monitors.specs[0]))  # sph_core.levels: no bed there
    v = monitors.scene_values()
    assert v["scour"] == pytest.approx(monitors.bed0["scour"] - 0.0, abs=1e-12)
    assert v["scour"] == pytest.approx(0.06, abs=0.1 * dx)  # the lowest centre itself would read 0.05
    assert v["bed"] == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(v["beyond"])  # no bed at the start: still none
    monitors._column = lambda spec: -0.3 * dx  # a sparse last layer read below the floor's top
    assert monitors.scene_values()["scour"] == pytest.approx(monitors.bed0["scour"], abs=1e-12)  # the floor


def write_run(folder, series: dict, probes: dict, gap: bool = False):
    """Two 2D snapshots, a flat bed 0.6 m deep on a floor at z = 0 then a hole through it around
    x = 1, and a time series of the given scour probes at t = 0, 1, 2. gap: both without soil
    around x = 1.7 from the start."""
    keep = (lambda x: np.abs(x[:, 0] - 1.7) >= 0.2) if gap else (lambda x: np.ones(len(x), bool))
    flat = lattice(2, [2.0], lambda x: np.where(keep(x), 0.6, 0.0))
    hole = lattice(2, [2.0], lambda x: np.where((np.abs(x[:, 0] - 1.0) < 0.3) | ~keep(x), 0.0, 0.6))
    write_sand_snapshots(folder, [flat, hole], 1600.0, times=[0.0, 2.0], attrs={
        "probes": json.dumps({name: {"kind": "scour", "material": "sand", "point": [x]} for name, x in probes.items()})}, speed=0.1)
    write_h5(folder / "timeseries.h5", {"time": np.array([0.0, 1.0, 2.0]),
                                        **{k: np.array(v) for k, v in series.items()}}, {})


def test_report_says_eroded_to_the_floor(tmp_path):
    series = {"new": [0.0, 0.3, 0.6],  # a run that reads the floor: the depth to it
              "old": [0.0, 0.3, math.nan],  # a run before: nan where the floor was reached
              "near": [0.0, 0.3, 0.6 - 0.4 * DX],  # short of the floor by more than dx / 4
              "rim": [0.0, 0.1, 0.1]}
    write_run(tmp_path, series, {"new": 1.0, "old": 1.0, "near": 1.0, "rim": 0.5})
    r = report(tmp_path)
    probes = r["components"][0]["scour_probes"]
    for name in ("new", "old"):
        p = probes[name]
        assert p["floor_m"] == pytest.approx(0.6, abs=0.1 * DX)  # bed at 0.6, floor's top at 0
        assert p["reached_floor"] and p["final_at_floor"], name
        assert p["final_m"] == pytest.approx(p["floor_m"], abs=0.25 * DX)
        assert p["max_m"] == pytest.approx(p["floor_m"], abs=0.25 * DX) and p["t_max_s"] == 2.0
    assert not probes["near"]["reached_floor"] and not probes["rim"]["reached_floor"]
    lines = {line.split()[2]: line for line in describe(r).splitlines() if line.startswith("scour at ")}
    assert lines["new"].endswith("final 0.6 m (eroded to the floor)") and "nan" not in lines["old"]
    assert lines["old"].endswith("(eroded to the floor)") and "floor" not in lines["rim"]
    rows = {line.split(" | ")[0][2:]: line for line in (tmp_path / "report.md").read_text().splitlines()
            if line.startswith("| ") and line.count("|") == 6}
    assert "(eroded to the floor)" in rows["new"] and "(eroded to the floor)" in rows["old"]
    assert "floor" not in rows["near"] and "floor" not in rows["rim"]


def test_peak_never_nan_for_a_series_with_values():
    t = np.arange(4.0)
    p = _peak(t, np.array([0.0, 0.2, math.nan, math.nan]))  # depth to the floor unknown: the last value
    assert (p["max_m"], p["final_m"], p["t_max_s"]) == (0.2, 0.2, 1.0)
    assert p["reached_floor"] and p["final_at_floor"]
    p = _peak(t, np.array([0.0, 0.5, math.nan, 0.4]), floor=0.5, dx=0.1)  # at the floor, then refilled
    assert p["max_m"] == 0.5 and p["final_m"] == 0.4 and p["reached_floor"] and not p["final_at_floor"]
    assert math.isnan(_peak(t, np.full(4, math.nan))["final_m"])  # no bed at the probe, ever


def test_bed_eroded_to_the_floor_reads_the_depth_to_the_floor(tmp_path):
    """The bed profiles read the floor's top where the hole goes through (sph_core.levels: nan),
    so the deepest scour on the final bed is the depth to the floor, there, flagged; where there
    was no soil at the start (the gap around x = 1.7) the level stays nan."""
    import h5py

    write_run(tmp_path, {"old": [0.0, 0.3, math.nan]}, {"old": 1.0}, gap=True)
    r = report(tmp_path)
    bed = r["components"][0]["bed"]
    s, m = bed["final_max_scour"], bed["max_scour_over_time"]
    assert s["m"] == pytest.approx(0.6, abs=0.25 * DX) and s["floor_m"] == pytest.approx(0.6, abs=0.1 * DX)
    assert abs(s["at"][0] - 1.0) < 0.3 and s["reached_floor"]
    assert m["m"] == pytest.approx(0.6, abs=0.25 * DX) and m["t_s"] == 2.0 and m["reached_floor"]
    assert bed["final_max_deposit"]["m"] < 0.1 * DX  # nothing deposited
    with h5py.File(tmp_path / "bed" / "bed.h5", "r") as f:
        x, level, scour, at_floor = (np.asarray(f[k]) for k in ("x", "level", "scour", "at_floor"))
        assert f.attrs["floor_m"] == pytest.approx(0.0, abs=1e-12)  # lowest centres at dx / 2
    hole, gap = np.abs(x - 1.0) < 0.15, np.abs(x - 1.7) < 0.05
    assert at_floor[1][hole].all() and not at_floor[0].any() and not at_floor[1][np.abs(x - 0.4) < 0.2].any()
    assert level[1][hole] == pytest.approx(0.0, abs=1e-12) and scour[1][hole] == pytest.approx(0.6, abs=0.25 * DX)
    assert np.isnan(level[:, gap]).all() and not at_floor[:, gap].any()  # no bed at the start: none
    rows = (tmp_path / "bed" / "bed_t00002.000.csv").read_text().splitlines()[1:]
    values = {float(row.split(",")[0]): row for row in rows}
    assert "nan" not in values[min(values, key=lambda v: abs(v - 1.0))]  # the CSV: filled
    line = next(line for line in describe(r).splitlines() if line.startswith("final bed"))
    assert float(line.split("deepest scour ")[1].split()[0]) == pytest.approx(0.6, abs=0.25 * DX)


def test_summary_of_a_scour_that_turned_nan():
    """An old run's scour signal, nan once eroded to the floor: its end is nan, nothing breaks."""
    s = summary({"time": np.arange(3.0), "scour": np.array([0.0, 0.3, math.nan]),
                 "dry": np.full(3, math.nan)}, {"scour": "m"})
    assert math.isnan(s["scour"]["end"][0]) and s["scour"]["max"] == [0.3] and s["scour"]["unit"] == "m"
    assert math.isnan(s["dry"]["max"][0])
