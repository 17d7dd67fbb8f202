"""Native ship sway model (seed eqs. 18-21) against closed forms and the reference CSV."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from coupling.component import ComponentError
from coupling.ship_component import ShipSway
from ship_dynamics.brix import jet_velocity, thrust
from ship_dynamics.parameters import ShipParameters
from ship_dynamics.power import constant_power, linear_ramp, power_table
from ship_dynamics.sway import sway_acceleration, terminal_velocity, thruster_thrust, time_constant

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference"
BRIX_CSV = REFERENCE / "bow_thruster_brix_momentum_check.csv"
SEED_POWER = 2.5e6  # W, seed sec. 4.1


def reference_rows() -> list[dict[str, str]]:
    if not BRIX_CSV.is_file():
        pytest.skip(f"reference data not found at {BRIX_CSV} (shared/ is not beside the repository)")
    with BRIX_CSV.open() as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def run(ship: ShipSway, t_end: float, dt: float, inputs=None) -> list[tuple[float, dict]]:
    """Step a component from its time to t_end; (t, outputs) after each step."""
    out = []
    t = ship.time
    while t < t_end - 1e-9:
        if inputs:
            ship.set_inputs(inputs(t))
        ship.advance(t, dt)
        t = t + dt
        assert ship.time == t  # lands exactly at t + dt
        out.append((t, ship.get_outputs()))
    return out


# Brix momentum theory, eqs. 18-19, against the reference table


@pytest.mark.parametrize("rho", [1000.0, 1025.0])
def test_brix_jet_velocity_and_thrust_match_reference(rho):
    row = next(r for r in reference_rows() if float(r["rho_kg_m3"]) == rho and r["thrust_case"] == "momentum")
    assert jet_velocity(SEED_POWER, 3.0, rho) == pytest.approx(float(row["v_T_m_s"]), abs=5.1e-5)
    assert thrust(SEED_POWER, 3.0, rho) == pytest.approx(float(row["T_N"]), abs=0.051)
    # eq. 19 as printed: T = 2 P_T / v_T
    assert thrust(SEED_POWER, 3.0, rho) == pytest.approx(2 * SEED_POWER / jet_velocity(SEED_POWER, 3.0, rho), rel=1e-14)


def test_default_ship_thrust_is_computed_not_the_seeds_6e6():
    params = ShipParameters()
    value = thruster_thrust(params, SEED_POWER)
    assert value == pytest.approx(5.658e5, rel=1e-3)  # NOTES.md item 1
    assert thruster_thrust(params, 0.0) == 0.0 and jet_velocity(0.0, 3.0, 1025.0) == 0.0
    with pytest.raises(ValueError, match="negative"):
        thrust(-1.0, 3.0, 1025.0)


@pytest.mark.parametrize("case", ["momentum", "6e5", "6e6"])
@pytest.mark.parametrize("rho", [1000.0, 1025.0])
def test_terminal_velocity_and_time_constant_match_reference(rho, case):
    row = next(r for r in reference_rows() if float(r["rho_kg_m3"]) == rho and r["thrust_case"] == case)
    params = ShipParameters(water_density=rho)
    force = float(row["T_N"])
    assert terminal_velocity(params, force) == pytest.approx(float(row["v_inf_m_s"]), abs=5.1e-5)
    assert time_constant(params, force) == pytest.approx(float(row["tau_s"]), abs=5.1e-3)


# Integration of eq. 21 against v = v_inf tanh(t / tau)


@pytest.mark.parametrize("rho", [1000.0, 1025.0])
def test_sway_follows_tanh_closed_form_to_1e_6(rho):
    params = ShipParameters(water_density=rho)
    force = thruster_thrust(params, SEED_POWER)
    v_inf = math.sqrt(2 * force / (rho * 1.0 * 4000.0))  # written out, not the helper
    tau = 2.0e8 * v_inf / force
    ship = ShipSway(params, constant_power(SEED_POWER))
    ship.initialise(0.0)
    # uneven coupling steps, one of them many substeps long
    steps = [0.7, 1.3, 10.0, 0.05] * 100
    t = 0.0
    worst = 0.0
    for dt in steps:
        ship.advance(t, dt)
        t = t + dt
        assert ship.time == t
        out = ship.get_outputs()
        v_exact = v_inf * math.tanh(t / tau)
        x_exact = v_inf * tau * math.log(math.cosh(t / tau))
        worst = max(worst, abs(out["velocity"] / v_exact - 1), abs(out["displacement"] / x_exact - 1))
    assert t > 5 * tau
    assert worst < 1e-6


def test_time_to_99_percent_matches_reference():
    row = next(r for r in reference_rows() if r["rho_kg_m3"] == "1025" and r["thrust_case"] == "momentum")
    ship = ShipSway(ShipParameters(), constant_power(SEED_POWER))
    ship.initialise(0.0)
    history = run(ship, 600.0, 1.0)
    v_inf = math.sqrt(2 * thruster_thrust(ShipParameters(), SEED_POWER) / (1025.0 * 4000.0))
    (t0, a), (t1, b) = next(
        (p, q) for p, q in zip(history, history[1:]) if q[1]["velocity"] >= 0.99 * v_inf > p[1]["velocity"]
    )
    t99 = t0 + (0.99 * v_inf - a["velocity"]) / (b["velocity"] - a["velocity"]) * (t1 - t0)
    assert t99 == pytest.approx(float(row["t99_s"]), abs=0.1)


# Signs: thrust direction positive, drag opposes motion, F_ext scaled


def test_drag_opposes_motion_in_both_directions():
    params = ShipParameters()
    force = thruster_thrust(params, SEED_POWER)
    drag = 0.5 * 1025.0 * 1.0 * 4000.0 * 0.3**2
    assert sway_acceleration(params, 0.3, force, 0.0) == pytest.approx((force - drag) / 2e8, rel=1e-14)
    assert sway_acceleration(params, -0.3, force, 0.0) == pytest.approx((force + drag) / 2e8, rel=1e-14)


def test_external_force_is_scaled_and_reverses_the_ship():
    params = ShipParameters(section_scale=33.4)
    force = thruster_thrust(params, SEED_POWER)
    hull = -4.0 * force / 33.4  # section force; the whole ship feels -4 T, net -3 T
    ship = ShipSway(params, constant_power(SEED_POWER))
    ship.initialise(0.0)
    final = run(ship, 3000.0, 5.0, inputs=lambda t: {"hydro_force": hull})[-1][1]
    v_expected = -math.sqrt(2 * 3 * force / (1025.0 * 4000.0))
    assert final["velocity"] == pytest.approx(v_expected, rel=1e-6)
    assert final["displacement"] < 0.0


def test_power_input_overrides_schedule_and_drag_alone_decelerates():
    """After the power input sets 0 W, dv/dt = -c v^2 gives v = v0 / (1 + c v0 t)."""
    params = ShipParameters()
    ship = ShipSway(params, constant_power(SEED_POWER))
    ship.initialise(0.0)
    v0 = run(ship, 300.0, 1.0)[-1][1]["velocity"]
    ship.set_inputs({"power": 0.0})
    assert ship.get_outputs()["thrust"] == 0.0 and ship.get_outputs()["jet_velocity"] == 0.0
    history = run(ship, 900.0, 1.0)
    c = 0.5 * 1025.0 * 4000.0 / 2e8
    for t, out in history:
        assert out["velocity"] == pytest.approx(v0 / (1 + c * v0 * (t - 300.0)), rel=1e-6)


def test_ramp_and_table_schedules_set_the_thrust():
    params = ShipParameters()
    ramp = ShipSway(params, linear_ramp(SEED_POWER, ramp_time=100.0))
    table = ShipSway(params, power_table([0.0, 50.0, 100.0], [0.0, 0.5 * SEED_POWER, SEED_POWER]))
    for ship in (ramp, table):
        ship.initialise(0.0)
        out = run(ship, 25.0, 0.5)[-1][1]
        assert out["thrust"] == pytest.approx(thruster_thrust(params, 0.25 * SEED_POWER), rel=1e-12)
        out = run(ship, 150.0, 0.5)[-1][1]
        assert out["thrust"] == pytest.approx(thruster_thrust(params, SEED_POWER), rel=1e-12)
    assert ramp.get_outputs()["velocity"] == table.get_outputs()["velocity"]


# Component lifecycle


def test_save_restore_allows_an_exact_retry():
    ship = ShipSway(ShipParameters(section_scale=10.0), linear_ramp(SEED_POWER, 20.0))
    ship.initialise(0.0)
    run(ship, 30.0, 1.0, inputs=lambda t: {"hydro_force": 1e4 * math.sin(t)})
    saved = ship.save_state()
    ship.set_inputs({"hydro_force": 5e4})
    ship.advance(30.0, 2.0)
    first = ship.get_outputs()
    ship.restore_state(saved)
    assert ship.time == 30.0
    ship.set_inputs({"hydro_force": -5e4})  # a rejected try with other inputs
    ship.advance(30.0, 2.0)
    assert ship.get_outputs()["velocity"] != first["velocity"]
    ship.restore_state(saved)
    ship.set_inputs({"hydro_force": 5e4})
    ship.advance(30.0, 2.0)
    assert ship.get_outputs() == first


def test_component_rejects_bad_use():
    ship = ShipSway()
    ship.initialise(0.0)
    with pytest.raises(ComponentError, match="no input port"):
        ship.set_inputs({"rudder": 1.0})
    with pytest.raises(ComponentError, match="'power' must not be negative"):
        ship.set_inputs({"power": -1.0})
    with pytest.raises(ComponentError, match="'hydro_force' must be finite"):
        ship.set_inputs({"hydro_force": float("nan")})
    with pytest.raises(ComponentError, match="at 0.0 s"):
        ship.advance(5.0, 1.0)
    with pytest.raises(ComponentError, match="bad step"):
        ship.advance(0.0, 0.0)
    with pytest.raises(ValueError, match="ship_mass must be positive"):
        ShipParameters(ship_mass=0.0)
    ports = {p.name: (p.direction, p.unit) for p in ship.ports()}
    assert ports == {
        "hydro_force": ("in", "N"),
        "power": ("in", "W"),
        "velocity": ("out", "m/s"),
        "displacement": ("out", "m"),
        "thrust": ("out", "N"),
        "jet_velocity": ("out", "m/s"),
    }
