"""Waves: linear dispersion, wavemaker theory, wave specifications and paddle kinematics.

    from waves import RegularWave, flap_motion, paddle_kinematics
    wave = RegularWave.from_table({"depth": 3.0, "height": 0.325, "period": 7.5})
    kinematics = paddle_kinematics(flap_motion(wave), 1.0)  # pose and velocities at t = 1 s
"""
from waves.dispersion import (
    GRAVITY,
    group_velocity,
    period_from_wavelength,
    wavelength_from_period,
    wavenumber_from_period,
)
from waves.paddle import (
    FlapMotion,
    PaddleKinematics,
    PistonMotion,
    flap_motion,
    paddle_kinematics,
    paddle_points,
    piston_motion,
    rigid_body_velocity,
)
from waves.spec import InconsistentWaveError, RegularWave, WaveSpecError
from waves.wavemaker import flap_angle_amplitude, flap_transfer, piston_transfer, stroke_for_height

__all__ = [
    "GRAVITY",
    "FlapMotion",
    "InconsistentWaveError",
    "PaddleKinematics",
    "PistonMotion",
    "RegularWave",
    "WaveSpecError",
    "flap_angle_amplitude",
    "flap_motion",
    "flap_transfer",
    "group_velocity",
    "paddle_kinematics",
    "paddle_points",
    "period_from_wavelength",
    "piston_motion",
    "piston_transfer",
    "rigid_body_velocity",
    "stroke_for_height",
    "wavelength_from_period",
    "wavenumber_from_period",
]

