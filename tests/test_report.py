"""`kolk report` on a tiny run of a water/soil scene: every figure is a real picture, the bed
data and the summary are written, ParaView files list every snapshot, the log holds the run."""
import json

import numpy as np
import pytest
from matplotlib.image import imread

from coupling.cli import main
from coupling.report import report
from sph_core.cases import louvain_dict
from sph_core.run import run_scene
from sph_core.scene import scene_from_dict

FIGURES = ["scour_probes.png", "bed_profiles.png", "bed_map.png", "phases_initial.png", "phases_final.png",
           "velocity_final.png"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = louvain_dict(0.02, end_time=0.06)
    d["monitors"] = [{"name": "scour_x1_1", "kind": "scour", "material": "sand", "point": [1.1]},
                     {"name": "bed_x0_5", "kind": "bed", "material": "sand", "point": [0.5]}]
    d["output"] = {"snapshot_interval": 0.02, "monitor_interval": 0.005, "vtk": True}
    out = tmp_path_factory.mktemp("louvain")
    summary = run_scene(scene_from_dict(d, "louvain_tiny"), out, progress=False)
    return out, summary, report(out, vtk=False)


def not_blank(path) -> bool:
    """More than 1 % of the pixels differ from the commonest colour."""
    img = imread(path)[..., :3].reshape(-1, 3)
    colours, counts = np.unique((img * 255).astype(np.uint8), axis=0, return_counts=True)
    return len(colours) > 2 and 1.0 - counts.max() / counts.sum() > 0.01


def test_every_figure_is_a_picture(run):
    out, _, r = run
    figures = r["components"][0]["figures"]
    assert sorted(f.rsplit("/", 1)[-1] for f in figures) == sorted(FIGURES)
    for f in [*figures, r["figure"]]:
        assert not_blank(f), f


def test_scour_probe_and_bed_data(run):
    out, _, r = run
    c = r["components"][0]
    assert list(c["scour_probes"]) == ["scour_x1_1"]  # the bed monitor is no scour probe
    with np.errstate(invalid="ignore"):
        import h5py
        with h5py.File(out / "bed" / "bed.h5", "r") as f:
            level, scour, x, t = (np.asarray(f[k]) for k in ("level", "scour", "x", "time"))
    assert t.tolist() == pytest.approx([0.0, 0.02, 0.04, 0.06])
    assert level.shape == (4, x.size) and x.size > 90  # one point per spacing over the 2 m bed
    inner = (x > 0.1) & (x < 1.9)
    assert np.abs(level[0][inner] - 0.06).max() < 0.01  # the bed's top at the start
    assert np.array_equal(scour, level[0] - level)
    assert len(list((out / "bed").glob("bed_t*.csv"))) == 4
    md = (out / "report.md").read_text()
    assert "scour_x1_1" in md and "deepest scour" in md and "![bed_profiles]" in md


def test_paraview_files_list_every_snapshot(run):
    import pyvista as pv

    out, summary, _ = run
    pvd = (out / "particles.pvd").read_text()
    files = [line.split('file="')[1].split('"')[0] for line in pvd.splitlines() if "file=" in line]
    assert len(files) == summary["snapshots"] == 4
    cloud = pv.read(out / files[-1])
    assert cloud.n_points == summary["particles"]
    assert {"velocity", "phase", "density", "pressure"} <= set(cloud.point_data.keys())


def test_run_log_holds_scene_versions_and_timings(run):
    out, summary, _ = run
    log = (out / "run.log").read_text()
    assert "versions: python" in log and "numba" in log
    assert f"finished: {summary['steps']} steps" in log


def test_report_command_json(run, capsys):
    out, _, _ = run
    assert main(["report", str(out), "--json", "--times", "0.05"]) == 0
    r = json.loads(capsys.readouterr().out.splitlines()[-1])
    bed = r["components"][0]["bed"]
    assert bed["times_s"] == pytest.approx([0.0, 0.06])  # the first, and the nearest to 0.05 s
    assert r["cost"]["particles"] > 0 and r["components"][0]["scour_probes"]["scour_x1_1"]["point"] == [1.1]


def test_report_of_a_3d_run_maps_the_bed(tmp_path):
    """Two synthetic 3D snapshots, a flat bed then a pit: topography map, centre-line profile and
    renders, and the deepest scour found at the pit."""
    from sph_core.output import write_h5

    dx = 0.05
    axes = [np.arange(0, 1.0, dx) + dx / 2, np.arange(0, 0.6, dx) + dx / 2, np.arange(0, 0.3, dx) + dx / 2]
    grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    pit = np.hypot(grid[:, 0] - 0.5, grid[:, 1] - 0.3) < 0.2
    probes = json.dumps({"scour_c": {"kind": "scour", "material": "sand", "point": [0.5, 0.3]}})
    for k, pos in enumerate([grid, grid[~pit | (grid[:, 2] < 0.15)]]):
        n = len(pos)
        write_h5(tmp_path / "snapshots" / f"snap_{k:05d}.h5",
                 {"position": pos, "mass": np.full(n, 1600 * dx ** 3), "density": np.full(n, 1600.0),
                  "material": np.zeros(n, np.int32), "wall_group": np.full(n, -1), "velocity": 0.1 * pos,
                  "phase": np.full(n, 2, np.int8)},
                 {"time": float(k), "dim": 3, "dx": dx, "materials": '["sand"]', "soil_materials": '["sand"]',
                  "probes": probes})
    write_h5(tmp_path / "timeseries.h5", {"time": np.array([0.0, 1.0]), "scour_c": np.array([0.0, 0.15])}, {})
    r = report(tmp_path)
    c = r["components"][0]
    assert c["bed"]["final_max_scour"]["m"] == pytest.approx(0.15, abs=0.5 * dx)
    assert np.hypot(*(np.array(c["bed"]["final_max_scour"]["at"]) - [0.5, 0.3])) < 0.2
    assert c["scour_probes"]["scour_c"]["max_m"] == 0.15
    for f in c["figures"]:
        assert not_blank(f), f
