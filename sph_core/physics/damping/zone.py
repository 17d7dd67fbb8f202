"""A damping zone (sponge layer) that absorbs waves at the end of a tank; not in the seed.

Fluid particles past the zone's start lose velocity as v <- v exp(-rate s^2 dt) each step,
s in [0, 1] their distance into the zone along start -> end over its length (1 beyond the
end). The quadratic ramp keeps the zone itself from reflecting, as in DualSPHysics'
damping zones (Altomare et al. 2017)."""
import math
from typing import NamedTuple

from numba import njit, prange

from sph_core.physics.declare import REQUIRED, Effect, Param

RATE = 5.0  # default decay rate at the zone's end [1/s]


class DampingZone(NamedTuple):
    x0: float  # start [m]
    y0: float
    z0: float
    ex: float  # direction start -> end over the length [1/m]
    ey: float
    ez: float
    rate: float  # [1/s]


def damping_zone_for(start, end, rate: float) -> DampingZone:
    d = [b - a for a, b in zip(start, end)]
    length2 = sum(c * c for c in d)
    return DampingZone(*start, *(c / length2 for c in d), rate)


@njit(cache=True, parallel=True)
def damp_velocities(pos, vel, movable, zone, dt):
    for i in prange(movable.size):
        if not movable[i]:
            continue
        s = ((pos[i, 0] - zone.x0) * zone.ex + (pos[i, 1] - zone.y0) * zone.ey
             + (pos[i, 2] - zone.z0) * zone.ez)
        if s <= 0.0:
            continue
        s = min(s, 1.0)
        f = math.exp(-zone.rate * s * s * dt)
        vel[i, 0] *= f
        vel[i, 1] *= f
        vel[i, 2] *= f


def _check(parsed, table, materials, source):
    if parsed["start"] == parsed["end"]:
        raise table.fail("end", table.data["end"], "must differ from start (the zone has a length)")


EFFECT = Effect(
    "damping", "a wave-absorbing zone: velocities decay past its start",
    lambda setup, e: damping_zone_for(e["start"], e["end"], e["rate"]),
    params=(Param("start", REQUIRED, "m", "where the zone starts (dim numbers)", kind="vector", pad=True),
            Param("end", REQUIRED, "m", "where it reaches its full rate (dim numbers)", kind="vector", pad=True),
            Param("rate", RATE, "1/s", "decay rate at the end", min=0.0)),
    check=_check, seed="not in the seed")
