"""PaddleComponent (coupling.paddle_component): ports, outputs against waves.paddle, exact stepping and state."""
import math

import numpy as np
import pytest

from coupling.component import Component, ComponentError
from coupling.paddle_component import PaddleComponent
from waves.paddle import (
    flap_angle,
    flap_motion,
    paddle_kinematics,
    paddle_points,
    piston_motion,
    rigid_body_velocity,
    still_water_displacement,
)
from waves.spec import RegularWave

SHORT = RegularWave.from_table({"depth": 3.0, "height": 0.75, "period": 2.5})


def make_flap(t0=0.0):
    paddle = PaddleComponent(flap_motion(SHORT, pivot=(0.0, 2.2), ramp_periods=2))
    paddle.initialise(t0)
    return paddle


def test_ports():
    paddle = make_flap()
    assert isinstance(paddle, Component)
    ports = {p.name: p for p in paddle.ports()}
    assert {name: (p.unit, p.size, p.direction) for name, p in ports.items()} == {
        "pose": ("m|m|rad", 3, "out"),
        "velocity": ("m/s", 2, "out"),
        "omega": ("rad/s", 1, "out"),
        "angle": ("rad", 1, "out"),
        "displacement": ("m", 1, "out"),
    }
    paddle.set_inputs({})
    with pytest.raises(ComponentError, match="no input"):
        paddle.set_inputs({"force": 1.0})


def test_outputs_match_paddle_functions():
    paddle = make_flap()
    motion = paddle.motion
    t, dt = 0.0, 0.013
    for _ in range(700):  # past the 5 s ramp
        paddle.advance(t, dt)
        assert paddle.time == t + dt  # moves to t + dt exactly
        t = t + dt
        out = paddle.get_outputs()
        k = paddle_kinematics(motion, t)
        np.testing.assert_array_equal(out["pose"], k.pose)
        np.testing.assert_array_equal(out["velocity"], k.velocity)
        assert out["omega"] == k.omega
        assert out["angle"] == flap_angle(motion, t)[0] == -out["pose"][2]
        assert out["displacement"] == still_water_displacement(motion, t)
    assert max(abs(flap_angle(motion, 5.0 + s)[0]) for s in np.linspace(0, 2.5, 101)) == pytest.approx(
        SHORT.flap_angle_amplitude(), rel=1e-3
    )


def test_omega_sign_matches_angle_and_point_motion():
    paddle = make_flap(t0=3.0)
    rest = np.array([[0.0, 2.2], [0.0, 3.7], [0.0, 5.2], [-0.05, 5.0]])
    before = paddle.get_outputs()
    dt = 1e-6
    paddle.advance(3.0, dt)
    after = paddle.get_outputs()
    mid_omega = 0.5 * (before["omega"] + after["omega"])
    assert mid_omega == pytest.approx(-(after["angle"] - before["angle"]) / dt, rel=1e-6)
    pivot = np.array(paddle.motion.pivot)
    fd = (paddle_points(rest, pivot, after["pose"]) - paddle_points(rest, pivot, before["pose"])) / dt
    points = paddle_points(rest, pivot, before["pose"])
    v = rigid_body_velocity(points, pivot + before["pose"][:2], before["velocity"], before["omega"])
    np.testing.assert_allclose(v, fd, rtol=0, atol=1e-5)
    assert np.max(np.abs(v)) > 0.1


def test_save_restore_is_exact():
    paddle = make_flap()
    t = 0.0
    for _ in range(100):
        paddle.advance(t, 0.01)
        t = paddle.time
    state = paddle.save_state()
    saved_outputs = paddle.get_outputs()
    first = []
    for _ in range(37):
        paddle.advance(paddle.time, 0.031)
        first.append(paddle.get_outputs())
    paddle.restore_state(state)
    assert paddle.time == t
    restored = paddle.get_outputs()
    np.testing.assert_array_equal(restored["pose"], saved_outputs["pose"])
    assert restored["omega"] == saved_outputs["omega"]
    for expected in first:
        paddle.advance(paddle.time, 0.031)
        out = paddle.get_outputs()
        for name in expected:
            np.testing.assert_array_equal(out[name], expected[name])


def test_advance_from_the_wrong_time_is_refused():
    paddle = make_flap(t0=1.0)
    with pytest.raises(ComponentError, match="advance from"):
        paddle.advance(0.5, 0.1)
    with pytest.raises(ComponentError):
        paddle.advance(1.0, -0.1)
    paddle.advance(1.0 + 1e-12, 0.1)  # round-off in the caller's clock is accepted


def test_piston_component():
    paddle = PaddleComponent(piston_motion(SHORT, second_order=True), name="piston")
    paddle.initialise(0.0)
    paddle.advance(0.0, 8.3)
    out = paddle.get_outputs()
    assert out["angle"] == 0.0 and out["omega"] == 0.0
    assert out["displacement"] == out["pose"][0] != 0.0
    assert out["pose"][1] == out["pose"][2] == 0.0 and out["velocity"][1] == 0.0


def test_public_surface():
    import coupling
    import waves

    assert coupling.PaddleComponent is PaddleComponent
    assert not hasattr(waves, "PaddleComponent")  # waves holds the plain models only
    wave = waves.RegularWave.from_table({"depth": 3.0, "height": 0.325, "period": 7.5})
    assert math.isclose(wave.wavelength, waves.wavelength_from_period(7.5, 3.0))
    with pytest.raises(TypeError):
        PaddleComponent("flap")
