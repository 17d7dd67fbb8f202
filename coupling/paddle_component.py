"""The wave paddle (waves.paddle) as a coupled component.

The paddle's motion is a prescribed function of time (waves.paddle), so its whole state is the
current time: advance moves it to t + dt exactly and save/restore are exact. It has no inputs.

Outputs, all at the current time (conventions in waves.paddle):
    pose          size 3, unit "m|m|rad": [dx, dz] displacement of the pivot from rest [m],
                  rotation phi about the pivot [rad], counter-clockwise (x towards z) positive
    velocity      size 2, "m/s": pivot translation velocity [u_x, u_z]
    omega         size 1, "rad/s": angular velocity d phi/dt about the pivot, counter-clockwise
    angle         size 1, "rad": flap angle theta = -phi, top towards +x (the beach) positive;
                  0 for a piston
    displacement  size 1, "m": horizontal paddle excursion at the still-water level,
                  hinge_depth tan(theta) for a flap, X for a piston
A paddle point with rest position x0 is at waves.paddle.paddle_points(x0, motion.pivot, pose)
and moves with waves.paddle.rigid_body_velocity(x, np.add(motion.pivot, pose[:2]), velocity,
omega).
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from coupling.component import Component, ComponentError, Port, Value
from waves.paddle import FlapMotion, PistonMotion, paddle_kinematics, still_water_displacement


class PaddleComponent(Component):
    """A flap or piston paddle driven by a FlapMotion or PistonMotion."""

    def __init__(self, motion: FlapMotion | PistonMotion, name: str = "paddle", wave=None) -> None:
        """wave: the RegularWave the motion was made for, kept for analysis (optional)."""
        if not isinstance(motion, (FlapMotion, PistonMotion)):
            raise TypeError(f"motion must be a FlapMotion or PistonMotion, got {type(motion).__name__}")
        self.motion = motion
        self.wave = wave
        self.name = name
        self._time = 0.0

    @property
    def time(self) -> float:
        """Current time [s]."""
        return self._time

    def ports(self) -> list[Port]:
        return [
            Port("pose", "m|m|rad", "out", 3, description="pivot [dx, dz] from rest, rotation about pivot (ccw)"),
            Port("velocity", "m/s", "out", 2, description="pivot translation velocity [u_x, u_z]"),
            Port("omega", "rad/s", "out", 1, description="angular velocity about the pivot (ccw)"),
            Port("angle", "rad", "out", 1, description="flap angle, top towards +x positive (0 for a piston)"),
            Port("displacement", "m", "out", 1, description="paddle excursion at the still-water level"),
        ]

    def initialise(self, t0: float) -> None:
        if not math.isfinite(t0):
            raise ComponentError(f"component {self.name!r}: start time must be finite, got {t0!r}")
        self._time = float(t0)

    def set_inputs(self, values: Mapping[str, Value]) -> None:
        self.check_input_names(values)

    def advance(self, t: float, dt: float) -> None:
        if not (math.isfinite(t) and math.isfinite(dt) and dt >= 0.0):
            raise ComponentError(f"component {self.name!r}: bad step t = {t!r}, dt = {dt!r}")
        self.check_advance_time(t)
        self._time = t + dt

    def get_outputs(self) -> dict[str, Value]:
        kinematics = paddle_kinematics(self.motion, self._time)
        pose = kinematics.pose
        angle = -float(pose[2]) if isinstance(self.motion, FlapMotion) else 0.0
        return {
            "pose": pose,
            "velocity": kinematics.velocity,
            "omega": float(kinematics.omega),
            "angle": angle,
            "displacement": float(still_water_displacement(self.motion, self._time)),
        }

    def save_state(self) -> Any:
        return self._time

    def restore_state(self, state: Any) -> None:
        self._time = float(state)
