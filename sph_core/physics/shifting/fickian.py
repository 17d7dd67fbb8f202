"""Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012), sized as Sun, Colagrossi,
Marrone & Zhang (2017) size the delta+-SPH shift; not in the seed.

In a shear flow the particles of weakly compressible SPH drift out of a uniform arrangement,
and the sums of eq. 7 and eq. 3 lose their accuracy with them (docs/physics.md). After each
drift every fluid particle is moved a little down the gradient of the particle concentration,

    dr_i = -A h v_ref dt sum_j grad_i W_ij V_j,

A = 2: Sun et al.'s CFL Ma (2 h_s)^2 with h_s = h / 2 the smoothing length (h the support
radius) and v_ref the scene's reference velocity (c = 10 v_ref). Sun et al.'s anti-clumping
factor is left out (docs/physics.md). The shift is at most 0.1 dx a step. The sum runs over
walls too, so fluid keeps its spacing from them. The particle takes the velocity of the flow where it is
shifted to, v_i += (dr_i . grad) v_i (Xu, Stansby & Laurence 2009; Lind et al. 2012), with
grad v_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij over the velocities the strain rate sees (at
no-slip walls their mirrored ones); its density is kept. It is off near a free surface
(kernel sum Gamma_i = sum_j V_j W_ij, i and walls included, below SURFACE), where the
concentration gradient points out of the fluid and would spread it.
"""
import math
from typing import NamedTuple

from numba import njit, prange

from sph_core.kernel import dw_dr, w
from sph_core.neighbours import separation
from sph_core.physics.declare import Effect, Field, Param

COEFFICIENT = 2.0  # A [-]
MAX_SHIFT = 0.1  # largest shift a step [spacings]
SURFACE = 0.95  # kernel sum below which a particle is not shifted [-]


class Shifting(NamedTuple):
    rate: float  # A h v_ref [m^2/s]: times dt, the diffusion coefficient of the shift
    dx: float  # particle spacing [m]


def shifting_for(coefficient: float, h: float, v_ref: float, dx: float) -> Shifting:
    return Shifting(coefficient * h * v_ref, dx)


@njit(cache=True, parallel=True, error_model="numpy")
def shift_pass(parts, vel, lists, kern, shifting, dt, shift, dvel):
    """dr_i of every particle into shift and the velocity it takes with it into dvel (both
    zero at walls and near a free surface); vel: the velocities the strain rate sees."""
    pos, mass, rho, movable = parts.pos, parts.mass, parts.rho, parts.movable
    pair_start, pair_count, pairs, spread = lists
    h, sigma, three_d = kern.h, kern.sigma, kern.three_d
    w0 = w(0.0, h, sigma)
    coef = shifting.rate * dt
    cap = MAX_SHIFT * shifting.dx
    for k in prange(spread.size):
        i = spread[k]
        for a in range(3):
            shift[i, a] = dvel[i, a] = 0.0
        if not movable[i]:
            continue
        gx = gy = gz = 0.0
        gamma = mass[i] / rho[i] * w0
        # grad v, g_ab = d v_b / d x_a
        gxx = gxy = gxz = gyx = gyy = gyz = gzx = gzy = gzz = 0.0
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            rx, ry, rz, r2 = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos, j, three_d)
            r = math.sqrt(r2)
            if r >= h:  # a list with a skin reaches further
                continue
            vj = mass[j] / rho[j]
            wij = w(r, h, sigma)
            gamma += vj * wij
            fw = vj * dw_dr(r, h, sigma) / r
            ax, ay = fw * rx, fw * ry
            gx += ax
            gy += ay
            du, dv = vel[j, 0] - vel[i, 0], vel[j, 1] - vel[i, 1]
            gxx += du * ax
            gxy += dv * ax
            gyx += du * ay
            gyy += dv * ay
            if three_d is not None:
                az = fw * rz
                gz += az
                dq = vel[j, 2] - vel[i, 2]
                gxz += dq * ax
                gyz += dq * ay
                gzx += du * az
                gzy += dv * az
                gzz += dq * az
        if gamma < SURFACE:
            continue
        sx, sy, sz = -coef * gx, -coef * gy, -coef * gz
        size = math.sqrt(sx * sx + sy * sy + sz * sz)
        if size > cap:
            s = cap / size
            sx, sy, sz = s * sx, s * sy, s * sz
        shift[i, 0] = sx
        shift[i, 1] = sy
        shift[i, 2] = sz
        dvel[i, 0] = sx * gxx + sy * gyx + sz * gzx
        dvel[i, 1] = sx * gxy + sy * gyy + sz * gzy
        dvel[i, 2] = sx * gxz + sy * gyz + sz * gzz


@njit(cache=True, parallel=True)
def apply_shift(pos, vel, shift, dvel, movable):
    for i in prange(pos.shape[0]):
        if movable[i]:
            for c in range(3):
                pos[i, c] += shift[i, c]
                vel[i, c] += dvel[i, c]


EFFECT = Effect(
    "shifting", "Fickian particle shifting down the concentration gradient",
    lambda setup, e: shifting_for(e["coefficient"], setup.h, setup.v_max, setup.scene.dx),
    params=(Param("coefficient", COEFFICIENT, "1", "A of the shift", positive=True),),
    fields=(Field("shift_dv", 3),), seed="not in the seed")
