"""A safety net against wall penetration (not in the seed): a fluid and a wall particle closer
than r_wall repel by Monaghan's (1994) force

    d_wall [(r_wall / r)^4 - (r_wall / r)^2] r_ij / r^2    (per unit mass of the fluid particle),

the wall particle taking the reaction, with r_wall / r capped at 2 so the force stays finite.
With r_wall below the spacing it never acts on fluid resting at or moving along a wall (its
particles keep half a spacing from the wall's face), only on one driven in by an impact."""
from typing import NamedTuple

from numba import njit


class Repulsion(NamedTuple):
    r2: float  # r_wall^2 [m^2]
    d: float  # d_wall, v_max^2 [m^2/s^2]


@njit(cache=True, inline="always")
def repulsion_force(rep, parts, i, j, wall_i, rx, ry, rz, r2, three_d, a):
    """a = (ax, ay, az) with the safety net's force of pair ij added (nothing beyond r_wall or
    between two fluid or two wall particles)."""
    ax, ay, az = a
    if r2 < rep.r2 and parts.movable[i] != parts.movable[j]:
        q2 = min(rep.r2 / r2, 4.0)  # capped at r = r_wall / 2
        f = rep.d * (q2 * q2 - q2) / r2
        if wall_i:
            f *= parts.mass[j] / parts.mass[i]
        ax += f * rx
        ay += f * ry
        if three_d is not None:
            az += f * rz
    return ax, ay, az
