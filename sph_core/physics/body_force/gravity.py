"""A uniform acceleration (gravity, or any constant body force per unit mass), the
f_i / rho_i term of seed eq. 3."""
from typing import NamedTuple

from sph_core.constants import G  # noqa: F401  (gravity's default; importers read it here too)
from sph_core.physics.declare import Effect, Param, term, variant


class Gravity(NamedTuple):
    gx: float
    gy: float
    gz: float


@term(off=lambda gravity: (0.0, 0.0, 0.0))
def body_acceleration(gravity):
    """(gx, gy, gz) of the body force per unit mass; zeros when it is off."""


@variant(body_acceleration, Gravity)
def _body_acceleration(gravity):
    return gravity.gx, gravity.gy, gravity.gz


@term(off=lambda gravity, a: a)
def add_body_force(gravity, a):
    """a = (ax, ay, az) with the body force per unit mass added."""


@variant(add_body_force, Gravity)
def _add_body_force(gravity, a):
    return a[0] + gravity.gx, a[1] + gravity.gy, a[2] + gravity.gz


G_MAX = 1.0e4  # largest magnitude of g [m/s^2]


def default_g(dim: int) -> list:
    return [0.0] * (dim - 1) + [-G]


EFFECT = Effect(
    "gravity", "a uniform body force per unit mass", lambda setup, e: Gravity(*setup.gravity),
    params=(Param("g", default_g, "m/s^2", "acceleration vector (dim numbers)", kind="vector", max=G_MAX,
                  why="a geotechnical centrifuge reaches ~ 300 g = 3000 m/s^2"),),
    seed="f of eq. 3")
