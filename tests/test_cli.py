"""The `kolk` command: runs, JSON summaries, outputs and clear errors."""
import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from coupling.cli import main
from sph_core import Solver, run_scene, scene_from_dict
from sph_core.output import read_timeseries

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenes" / "dambreak_2d.toml"


def test_run_json_summary_and_outputs(tmp_path, capsys):
    assert main(["run", str(DEMO), "--steps", "30", "--out", str(tmp_path), "--json", "--quiet"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    s = json.loads(last)
    for k in ("particles", "steps", "sim_time", "wall_s", "peak_rss_bytes", "out"):
        assert k in s
    assert s["steps"] == 30 and s["particles"] > 800
    snaps = sorted((tmp_path / "snapshots").glob("snap_*.h5"))
    assert len(snaps) >= 2
    with h5py.File(snaps[-1]) as f:
        assert f["position"].shape == (s["particles"], 2)
        for k in ("velocity", "density", "pressure", "material", "viscosity"):
            assert f[k].shape[0] == s["particles"]
        assert f.attrs["time"] == pytest.approx(s["sim_time"])
    ts = read_timeseries(tmp_path / "timeseries.h5")
    assert {"time", "kinetic_energy", "front", "p_far_wall"} <= set(ts)
    assert not list(tmp_path.rglob(".*.tmp"))  # atomic writes leave no temporary file


def test_overrides_change_resolution_and_end_time(tmp_path, capsys):
    assert main(["run", str(DEMO), "--dx", "0.005", "--until", "0.002", "--out", str(tmp_path),
                 "--json", "--quiet"]) == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert s["sim_time"] == pytest.approx(0.002, rel=1e-12)
    assert s["particles"] < 1500  # the default dx gives 2078


@pytest.mark.parametrize("edit, key", [
    (lambda t: t.replace("dx = 0.0028575", "dx = -1.0"), "scene.dx = -1.0"),
    (lambda t: t.replace("end_time = 1.0", "end_time = 0"), "scene.end_time = 0"),
    (lambda t: t.replace('material = "water"\nmin = [0.0, 0.0]\nmax = [0.05715', 'material = "oil"\nmin = [0.0, 0.0]\nmax = [0.05715'),
     "blocks[0].material = 'oil'"),
    (lambda t: t.replace("[effects.xsph]", "[effects.xsph]\nepsilon = 0.2"), "effects.xsph.epsilon"),
])
def test_bad_scene_is_one_line_error_without_traceback(tmp_path, edit, key):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(DEMO.read_text()))
    p = subprocess.run([sys.executable, "-m", "coupling.cli", "run", str(bad), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert p.returncode == 1  # 2: an option that cannot apply
    err = p.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert str(bad) in err and key in err
    assert not (tmp_path / "o").exists()  # nothing started


def test_failing_run_keeps_what_it_wrote(tmp_path):
    scene = scene_from_dict(json.loads(json.dumps(_tiny())), "tiny")
    solver = Solver(scene)
    calls = {"n": 0}
    real = solver.step

    def failing_step(dt=None):
        calls["n"] += 1
        if calls["n"] > 20:
            raise RuntimeError("boom")
        return real(dt)

    solver.step = failing_step
    with pytest.raises(RuntimeError):
        run_scene(scene, tmp_path, progress=False, solver=solver)
    summary = json.loads((tmp_path / "run.json").read_text())
    assert summary["status"].startswith("failed") and summary["steps"] == 20
    ts = read_timeseries(tmp_path / "timeseries.h5")
    assert ts["time"].size >= 2 and np.all(np.isfinite(ts["kinetic_energy"]))


def test_disabled_effects_allocate_nothing():
    d = _tiny()
    d["effects"] = {"gravity": {}}
    s = Solver(scene_from_dict(d, "tiny"))
    assert s.fx.viscosity is None and s.fx.xsph is None and s.fx.density_diffusion is None and s.fx.damping is None
    assert s.fields.strain.size == 0 and s.fields.tau_rho2.size == 0 and s.fields.mu_eff.size == 0 and s.fields.xsph_dv.size == 0
    assert s.fields.corr.size == 0 and s.fx.gradient_correction is None
    on = Solver(scene_from_dict(_tiny(), "tiny"))
    assert on.fields.strain.shape == (on.particles.n, 6)


def _tiny():
    return {"scene": {"name": "tiny", "dim": 2, "dx": 0.02, "end_time": 0.05},
            "domain": {"min": [-0.1, -0.1], "max": [0.5, 0.5]},
            "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1e-3}],
            "blocks": [{"kind": "box", "material": "water", "min": [0, 0], "max": [0.1, 0.2]},
                       {"kind": "tank", "material": "water", "wall": "tank", "min": [0, 0], "max": [0.4, 0.3]}],
            "effects": {"gravity": {}, "viscosity": {}, "xsph": {}},
            "output": {"monitor_interval": 0.0005}}


def test_bench_louvain_times_each_effect_and_drops_what_needs_it(capsys):
    from sph_core.bench import effects_without, shares

    assert main(["bench", "--case", "louvain", "--particles", "1500", "--steps", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["effects"] == sorted(["gravity", "viscosity", "xsph", "turbulence", "soil", "suspension"])
    assert r["steps"] == 2 and 1000 < r["particles"] < 2500
    # the suspension model needs the soil model; viscosity is needed by all three soil laws
    assert "suspension" not in effects_without("louvain", "soil")
    assert effects_without("louvain", "viscosity") == ["gravity", "xsph"]
    s = shares(particles=1500, steps=1, repeats=1)
    assert [x["effect"] for x in s["shares"]] == s["effects"]
    assert next(x for x in s["shares"] if x["effect"] == "soil")["also_off"] == ["suspension"]
    assert main(["bench", "--case", "louvain", "--particles", "1500", "--steps", "2", "--skin", "0.05", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["skin"] == 0.05
    assert main(["bench", "--case", "louvain", "--off", "sand"]) == 2
    assert "unknown effect 'sand'" in capsys.readouterr().err


def test_bench_3d_case_reaches_its_particle_count_and_profile_accounts_for_the_step(capsys):
    assert main(["bench", "--case", "dambreak3d", "--particles", "3000", "--steps", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert 2400 < r["particles"] < 4500 and r["steps"] == 2  # walls and corners: the estimate is rough
    assert r["peak_rss_bytes"] >= r["baseline_rss_bytes"] > 0
    assert main(["bench", "--particles", "2000", "--profile", "--steps", "5", "--json"]) == 0
    p = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    names = [row["pass"] for row in p["passes"]]
    for name in ("rates_pass", "momentum_pass", "fill_pairs", "stress_pass", "kick", "drift", "other"):
        assert name in names
    assert sum(row["ms_per_step"] for row in p["passes"]) == pytest.approx(p["step_ms"], rel=1e-6)
    assert 15 < p["neighbours_mean"] < 25 and p["candidates_mean"] > p["neighbours_mean"]
    assert p["kernel_sum_ms"] > 0


def test_bench_contended_times_the_steps_beside_a_busy_process_it_stops(capsys):
    from sph_core.bench import competing_load

    with competing_load() as busy:
        assert busy.poll() is None  # running
    assert busy.poll() is not None  # and gone after
    assert main(["bench", "--particles", "1000", "--steps", "3", "--contended", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["contended"] is True and sum(r["steps_by_threads"].values()) == 3 + 5  # warm-up included
    assert main(["bench", "--suite", "--contended"]) == 2
    assert "has its contended rows already" in capsys.readouterr().err


def test_bench_sweep_points_run_in_their_own_processes():
    from sph_core.bench_suite import KEYS, sweep

    s = sweep("dambreak", (1000, 3000), threads=1)
    assert [p["threads"] for p in s["points"]] == [1, 1]
    assert s["points"][0]["particles"] < s["points"][1]["particles"]
    for p in s["points"]:
        assert all(k in p for k in KEYS) and p["steps"] >= 10
    assert s["cost_ratio"] >= 1.0 and s["bytes_per_particle"] > s["array_bytes_per_particle"] >= 0
    # walls list only the fluid and are a smaller share of the finer scene: more entries a particle
    entries = [p["entries_per_particle"] for p in s["points"]]
    fluid = [p["fluid_particles"] / p["particles"] for p in s["points"]]
    assert 3 < entries[0] < entries[1] < 20 and 0.1 < fluid[0] < fluid[1] < 0.9
    g = s["growth"]
    assert g["entry"] == pytest.approx(g["particle"] * entries[0] / entries[1], rel=1e-9)
    assert g["fluid"] == pytest.approx(g["particle"] * fluid[0] / fluid[1], rel=1e-9)


def test_study_accuracy_orders_of_the_ship_ode_and_the_coupling_step(tmp_path, capsys):
    """RK4 converges at order 4 in its substep; the Gauss-Seidel coupling with held inputs at
    order 1 in its macro step (error against a run at a ten times smaller step)."""
    assert main(["study", "accuracy", "--cases", "ship,coupling", "--out", str(tmp_path), "--json"]) == 0
    r = json.loads(capsys.readouterr().out.splitlines()[-1])
    orders = {c["name"]: c["order"] for c in r["cases"]}
    assert orders["ship"] == pytest.approx(4.0, abs=0.3) and orders["coupling"] == pytest.approx(1.0, abs=0.15)
    point = r["cases"][1]["points"][0]
    assert set(point) == {"param", "value", "particles", "steps", "wall_s", "error"} and point["particles"] > 0
    assert (tmp_path / "accuracy.csv").read_text().count("\n") == 1 + 4 + 3
    assert (tmp_path / "accuracy.png").stat().st_size > 10_000
    assert main(["study", "accuracy", "--cases", "tide"]) == 2
    assert "no case tide" in capsys.readouterr().err


def test_study_accuracy_soil_case_gives_each_law_at_three_spacings_and_their_limits(tmp_path, capsys, monkeypatch):
    """The 2D granular collapse (coarse spacings here) for both soil laws: mu(I), whose friction
    tan(Phi) is above the seed law's sin(Phi) / sqrt(2), stops shorter at every spacing; the
    table has each quantity's values, spread and extrapolation."""
    from coupling.validation import accuracy

    monkeypatch.setitem(accuracy.QUICK, "granular-collapse", (0.012, 0.01, 0.008))
    assert main(["study", "accuracy", "--cases", "granular-collapse", "--quick", "--out", str(tmp_path),
                 "--json"]) == 0
    r = json.loads(capsys.readouterr().out.splitlines()[-1])
    seed, mu_i = r["cases"]
    assert (seed["name"], mu_i["name"]) == ("granular-collapse (mohr-coulomb)", "granular-collapse (mu-i)")
    for a, b in zip(seed["points"], mu_i["points"]):
        assert a["value"] == b["value"] and b["quantities"]["runout_m"] < a["quantities"]["runout_m"] - 0.005
        assert b["quantities"]["edge_m"] < a["quantities"]["edge_m"]
    assert set(seed["limits"]) == {"edge_m", "runout_m", "extent_99_m", "height_m", "flank_angle_deg"}
    assert all(lim["spread"] >= 0 for lim in seed["limits"].values())
    table = (tmp_path / "accuracy.md").read_text()
    assert table.count("| granular-collapse (") == 2 * 5 + 2  # 5 quantities a law, and the main table


def test_bench_wave_tank_runs_its_scenes_effects_and_can_drop_the_gradient_correction(capsys):
    from sph_core.bench import case_effects

    assert "gradient_correction" in case_effects("wavetank")
    assert main(["bench", "--case", "wavetank", "--particles", "3000", "--steps", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["effects"] == sorted(case_effects("wavetank")) and r["steps"] == 2
    assert 2700 < r["particles"] < 3300  # the count scales as 1 / dx^2 from the scene's own
    assert main(["bench", "--case", "wavetank", "--particles", "3000", "--steps", "2", "--off",
                 "gradient_correction", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "gradient_correction" not in r["effects"] and "damping" in r["effects"]
