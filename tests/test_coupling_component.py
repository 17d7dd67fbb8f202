"""What Component declares for the master and run_cosim, and its defaults."""
from __future__ import annotations

import pytest

import coupling
from coupling.component import Component, ComponentError, Port
from coupling.damping import LinearDamping


class Held(Component):
    """A minimal component that keeps its own time and implements nothing optional."""

    name = "held"

    def __init__(self):
        self._time = 0.0

    @property
    def time(self):
        return self._time

    def ports(self):
        return [Port("u", "m/s", "in")]

    def set_inputs(self, values):
        self.check_input_names(values)

    def advance(self, t, dt):
        self.check_advance_time(t)
        self._time = t + dt

    def get_outputs(self):
        return {}

    def save_state(self):
        return self._time

    def restore_state(self, state):
        self._time = state


class Sloped(Held):
    def set_input_slopes(self, slopes):
        self.slopes = dict(slopes)


def test_defaults_hold_inputs_write_no_files_and_have_no_particles(tmp_path):
    held = Held()
    assert not held.accepts_slopes
    with pytest.raises(ComponentError, match="'held' holds its inputs"):
        held.set_input_slopes({"u": 1.0})
    held.set_output(tmp_path / "held")
    assert not (tmp_path / "held").exists()
    assert held.particle_stats() is None


def test_implementing_set_input_slopes_accepts_slopes():
    assert Sloped().accepts_slopes and LinearDamping(1.0).accepts_slopes


def test_advance_must_start_from_the_component_time():
    held = Held()
    held.advance(0.0, 0.5)
    held.advance(0.5 + 1e-12, 0.5)  # round-off in the caller's clock is accepted
    with pytest.raises(ComponentError, match=r"'held': asked to advance from t = 2.0 s but it is at 1\.0"):
        held.advance(2.0, 0.5)
    damping = LinearDamping(1.0)
    damping.initialise(3.0)
    with pytest.raises(ComponentError, match="asked to advance from t = 0.0 s but it is at 3.0 s"):
        damping.advance(0.0, 1.0)


def test_the_components_come_from_coupling():
    from coupling.fmu_ship_component import FmuShip
    from coupling.paddle_component import PaddleComponent
    from coupling.ship_component import ShipSway

    assert (coupling.ShipSway, coupling.FmuShip, coupling.PaddleComponent) == (ShipSway, FmuShip, PaddleComponent)
    assert coupling.LinearDamping is LinearDamping
