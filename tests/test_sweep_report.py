"""`kolk report SWEEP` on a sweep folder built by hand from three tiny runs of a water/soil
scene (`kolk run --dx/--until`): the table holds what `kolk report` of each variant gives, the
ensemble statistics are numpy's, failed variants are listed, a damaged sweep.json is one line."""
import csv
import json

import numpy as np
import pytest
from test_report import not_blank

from coupling.cli import main
from coupling.report import describe, report
from coupling.report.series import read_run
from coupling.report.sweep import is_sweep, sweep_report
from sph_core.cases import louvain_dict
from sph_core.schema import SceneError

KEY = "scene.dx"
RUNS = {"dx=0.04,m0": ("0.04", "0.04"), "dx=0.04,m1": ("0.04", "0.06"), "dx=0.03,m0": ("0.03", "0.04")}
FAILED = "failed: SimulationError: non-finite state at t = 0.01 s"


def toml(d: dict) -> str:
    """A scene dict as TOML (tables, arrays of tables, [effects.NAME] tables)."""
    lines = []
    for name, v in d.items():
        for table in v if isinstance(v, list) else [v]:
            lines.append(f"[[{name}]]" if isinstance(v, list) else f"[{name}]")
            lines += [f"{k} = {json.dumps(x)}" for k, x in table.items() if not isinstance(x, dict)]
            for k, x in table.items():
                if isinstance(x, dict):
                    lines += [f"[{name}.{k}]", *(f"{a} = {json.dumps(b)}" for a, b in x.items())]
    return "\n".join(lines) + "\n"


def variant(folder: str, dx: float, member: int, status: str = "finished") -> dict:
    return {"name": folder, "folder": folder, "values": {KEY: dx}, "member": member, "status": status,
            "command": ["kolk", "run", "..."], "wall_s": 1.0}


def write_sweep(folder, variants, ensemble):
    (folder / "sweep.json").write_text(json.dumps(
        {"kind": "kolk-sweep", "version": 1, "scene": "louvain.toml", "keys": [KEY], "zip": False,
         "ensemble": ensemble, "variants": variants}))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Three finished runs; the two dx = 0.04 m runs (to 0.04 and 0.06 s) stand for two members of
    an ensemble."""
    root = tmp_path_factory.mktemp("sweep")
    d = louvain_dict(0.05, end_time=0.06)
    d["monitors"] = [{"name": "scour_x1", "kind": "scour", "material": "sand", "point": [1.0]},
                     {"name": "gauge_x0_9", "kind": "surface", "material": "water", "point": [0.9]}]
    d["output"] = {"snapshot_interval": 0.02, "monitor_interval": 0.005}
    (root / "louvain.toml").write_text(toml(d))
    for name, (dx, until) in RUNS.items():
        assert main(["run", str(root / "louvain.toml"), "--dx", dx, "--until", until, "--quiet",
                     "--out", str(root / "ens" / name)]) == 0
    return root


@pytest.fixture(scope="module")
def ensemble(runs):
    """Ensembles of 2: dx = 0.04 m with both members, dx = 0.03 m with member 1 failed."""
    folder = runs / "ens"
    write_sweep(folder, [variant("dx=0.04,m0", 0.04, 0), variant("dx=0.04,m1", 0.04, 1),
                         variant("dx=0.03,m0", 0.03, 0), variant("dx=0.03,m1", 0.03, 1, FAILED)], 2)
    return folder, sweep_report(folder)


@pytest.fixture(scope="module")
def plain(runs):
    """No ensemble: one variant a spacing, folders in the ensemble sweep's folder; dx = 0.05 m failed."""
    folder = runs / "plain"
    folder.mkdir()
    write_sweep(folder, [variant("../ens/dx=0.04,m0", 0.04, 0), variant("../ens/dx=0.03,m0", 0.03, 0),
                         variant("dx=0.05", 0.05, 0, FAILED)], 1)
    return folder, report(folder)


def rows(folder):
    with open(folder / "sweep_results.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_table_holds_what_the_report_of_each_variant_gives(plain):
    folder, r = plain
    table = rows(folder)
    assert [row[KEY] for row in table] == ["0.04", "0.03", "0.05"]
    for row, name in zip(table[:2], ["dx=0.04,m0", "dx=0.03,m0"]):
        one = report(folder.parent / "ens" / name)
        c = one["components"][0]
        p = c["scour_probes"]["scour_x1"]
        assert float(row["scour_x1.max_m"]) == p["max_m"] and float(row["scour_x1.final_m"]) == p["final_m"]
        assert float(row["scour_x1.t_max_s"]) == p["t_max_s"]
        assert float(row["bed.deepest_scour_m"]) == c["bed"]["final_max_scour"]["m"]
        assert float(row["bed.highest_deposit_m"]) == c["bed"]["final_max_deposit"]["m"]
        assert int(row["particles"]) == one["cost"]["particles"] and int(row["steps"]) == one["cost"]["steps"]
        assert row["status"] == "finished" and row["members"] == "1"
    assert p["max_m"] != 0.0  # the sand moved at the probe: the equality above says something
    failed = table[2]
    assert failed["status"] == FAILED and failed["members"] == "0"
    assert failed["particles"] == failed["scour_x1.max_m"] == failed["bed.deepest_scour_m"] == ""


def test_wave_height_is_the_range_over_the_second_half(plain):
    folder, r = plain
    data, _ = read_run(folder.parent / "ens" / "dx=0.03,m0")
    t, level = data["time"], data["gauge_x0_9"]
    late = level[t >= t[-1] / 2]
    assert late.max() - late.min() != level.max() - level.min()  # the first half would differ
    assert float(rows(folder)[1]["gauge_x0_9.wave_height_m"]) == pytest.approx(late.max() - late.min(), rel=1e-12)


def test_ensemble_statistics_are_numpys(ensemble):
    folder, r = ensemble
    table = rows(folder)
    assert [row[KEY] for row in table] == ["0.04", "0.03"]  # one row per group
    members = [v["results"] for v in r["variants"][:2]]
    both, one = table
    assert both["members"] == "2" and both["status"] == "finished"
    for name in ["scour_x1.max_m", "bed.deepest_scour_m", "gauge_x0_9.wave_height_m"]:
        xs = np.array([m[name] for m in members])
        assert xs[0] != xs[1]  # the members differ
        assert float(both[f"{name}_mean"]) == np.mean(xs) and float(both[f"{name}_std"]) == np.std(xs, ddof=1)
        assert (float(both[f"{name}_min"]), float(both[f"{name}_max"])) == (xs.min(), xs.max())
        assert float(one[f"{name}_mean"]) == r["variants"][2]["results"][name] and one[f"{name}_std"] == "nan"
    assert one["members"] == "1" and one["status"] == f"1 of 2 finished; member 1: {FAILED}"
    assert float(both["steps"]) == np.mean([v["cost"]["steps"] for v in r["variants"][:2]])
    assert [g["members"] for g in r["groups"]] == [[0, 1], [0, 1]]


def test_figures_and_summary(ensemble):
    folder, r = ensemble
    names = sorted(f.rsplit("/", 1)[-1] for f in r["figures"])
    assert names == ["sweep_bed_profiles.png", "sweep_scour_scour_x1.png", "sweep_vs_scene.dx.png", "sweep_vs_wall_s.png"]
    for f in r["figures"]:
        assert not_blank(f), f
    md = (folder / "sweep_report.md").read_text()
    assert "![sweep_vs_scene.dx](sweep_vs_scene.dx.png)" in md and "member 1: failed" in md and " ± " in md


def test_report_command_prints_the_table(plain, capsys):
    folder, _ = plain
    assert is_sweep(folder) and not is_sweep(folder.parent / "ens" / "dx=0.03,m0")
    assert main(["report", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "3 variants, 2 finished" in out and FAILED[:30] in out and "scour_x1.max_m" in out
    assert main(["report", str(folder), "--json"]) == 0
    r = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert r["sweep"] == str(folder) and r["table"].endswith("sweep_results.csv") and len(r["variants"]) == 3
    assert describe(r).splitlines()[0].startswith(str(folder))


@pytest.mark.parametrize("text, words", [
    ("{not json", "not a readable sweep file"),
    (json.dumps({"kind": "kolk-sweep", "version": 1, "keys": [KEY]}), "no 'variants'"),
    (json.dumps({"kind": "kolk-sweep", "version": 1, "keys": [KEY],
                 "variants": [{"folder": "a", "status": "finished", "values": {}}]}),
     "variants[0].values lacks 'scene.dx'"),
    (json.dumps({"kind": "kolk-sweep", "version": 1, "keys": [KEY],
                 "variants": [{"folder": "a", "values": {KEY: 1}}]}), "no 'variants[0].status'"),
    (json.dumps({"kind": "run", "version": 1}), "'kind' = 'run'"),
])
def test_damaged_sweep_file_is_one_line(tmp_path, capsys, text, words):
    (tmp_path / "sweep.json").write_text(text)
    with pytest.raises(SceneError) as e:
        report(tmp_path)
    assert words in str(e.value) and str(tmp_path / "sweep.json") in str(e.value)
    assert main(["report", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


def test_coupled_run_folders(runs, plain):
    """A variant laid out as a coupled run writes it: signals fluid.<probe> at the top, snapshots
    in <variant>/fluid/; its results are those of the same run laid out plainly."""
    import shutil

    import h5py

    src, folder = runs / "ens" / "dx=0.03,m0", runs / "coupled"
    (folder / "v" / "fluid").mkdir(parents=True)
    shutil.copytree(src / "snapshots", folder / "v" / "fluid" / "snapshots")
    shutil.copy(src / "run.json", folder / "v")
    with h5py.File(src / "timeseries.h5") as f, h5py.File(folder / "v" / "timeseries.h5", "w") as g:
        for k in f:
            g[k if k == "time" else f"fluid.{k}"] = f[k][()]
        g.attrs["units"] = f.attrs["units"]
    write_sweep(folder, [variant("v", 0.03, 0), variant("w", 0.05, 0, "pending")], 1)
    r = sweep_report(folder)
    assert r["variants"][0]["results"] == plain[1]["variants"][1]["results"]
    assert "results" not in r["variants"][1] and rows(folder)[1]["status"] == "pending"
    assert (folder / "sweep_bed_profiles.png").is_file() and (folder / "sweep_scour_scour_x1.png").is_file()
