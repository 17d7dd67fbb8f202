"""The fused pair passes of one step (seed sec. 2.1-2.3): one loop over the neighbour lists
each, calling the terms the effect modules own. A term's off variant (its record None) does
nothing and numba compiles it out; so are the z terms in 2D (kern.three_d None).

Each pass reads every particle's neighbour list (neighbours.fill_pairs: the particles within
h, itself excluded), in gather form: particle i sums its own rates, so threads never write to
the same particle. Arguments are bundles, outputs last: parts (ParticleArrays), lists
(PairLists), kern (KernelParams), the records of the effects a pass reads (each None when
off; records travel as arguments of their own, as numba's parallel loops take no tuple of
tuples), out (the per-particle arrays, sph_core.effects.FieldArrays).
Each pass is a parallel loop over blocks of BLOCK particles, each block one call of a plain
loop (rates_block, ...) in which the terms are inlined, compiled without numba's reference
counting (_nrt=False: the loops allocate nothing): passing a bundle to a term otherwise counts
references to each of its arrays at every pair, four times the pair's own cost, and a
parallel loop body that writes through a bundle loses the stores (docs/physics.md).

Pair names: r_ij = x_i - x_j, v_ij = v_i - v_j, dw_ij = grad_i W_ij.
Tensors are stored as 6 components: xx, yy, zz, xy, xz, yz.
"""
import math

from numba import njit, prange


from sph_core.kernel import dw_dr, w
from sph_core.neighbours import separation
from sph_core.physics.body_force.gravity import add_body_force
from sph_core.physics.density_diffusion.fourtakas import diffusion_pair, diffusion_rate
from sph_core.physics.eos.tait import pressure
from sph_core.physics.gradient_correction.bonet_lok import pressure_force
from sph_core.physics.suspension.chezy import concentration_pair, concentration_start, concentration_store
from sph_core.physics.viscosity.newtonian import strain_pair, strain_store, stress_store, viscous_force
from sph_core.physics.walls.repulsion import repulsion_force
from sph_core.physics.xsph.monaghan import xsph_pair, xsph_store


BLOCK = 256  # particles a call of a block loop


@njit(cache=True, inline="always")
def blocks(n):
    return (n + BLOCK - 1) // BLOCK


@njit(cache=True, parallel=True, error_model="numpy")
def rates_pass(parts, lists, kern, xsph, diffusion, visc, susp, from_fluid, vel_visc, out):
    """Continuity (eq. 2) and the rates the effects add (rates_block)."""
    n = lists.spread.size
    for b in prange(blocks(n)):
        rates_block(b * BLOCK, min(n, (b + 1) * BLOCK), parts, lists, kern, xsph, diffusion, visc, susp,
                    from_fluid, vel_visc, out)


@njit(cache=True, error_model="numpy", _nrt=False)
def rates_block(start, stop, parts, lists, kern, xsph, diffusion, visc, susp, from_fluid, vel_visc, out):
    """Continuity (eq. 2) and, per effect, density diffusion, the XSPH correction (eq. 13),
    the strain rate of eq. 7 (from vel_visc: the velocity, or at walls its no-slip mirror)
    and the soil concentration of eq. 16, for the particles spread[start:stop]. With
    from_fluid wall particles are skipped: their density and strain come from
    physics/walls/generalised.py."""
    pos, vel, rho, mass, movable = parts.pos, parts.vel, parts.rho, parts.mass, parts.movable
    h, sigma, three_d = kern.h, kern.sigma, kern.three_d
    pair_start, pair_count, pairs, spread = lists
    drho = out.drho
    w0 = w(0.0, h, sigma)
    for k in range(start, stop):
        i = spread[k]
        if from_fluid and not movable[i]:
            drho[i] = 0.0
            xsph_store(xsph, (0.0, 0.0, 0.0), False, out, i)
            continue
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        ui, vi, wi = vel[i, 0], vel[i, 1], vel[i, 2]
        ai, bi, ci = vel_visc[i, 0], vel_visc[i, 1], vel_visc[i, 2]
        d = 0.0
        dd = 0.0
        s = (0.0, 0.0, 0.0)
        g = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        conc = concentration_start(susp, parts, i, w0)
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            rx, ry, rz, r2 = separation(xi, yi, zi, pos, j, three_d)
            r = math.sqrt(r2)
            f = dw_dr(r, h, sigma) / r
            dwx, dwy, dwz = f * rx, f * ry, f * rz
            du = vel[j, 0] - ui  # v_ji = v_j - v_i = -v_ij
            dv = vel[j, 1] - vi
            dq = vel[j, 2] - wi
            mj = mass[j]
            d -= mj * (du * dwx + dv * dwy)  # eq. 2
            if three_d is not None:
                d -= mj * dq * dwz
            dd = diffusion_pair(diffusion, dd, parts, i, j, rx, ry, rz, f, three_d)
            s = xsph_pair(xsph, s, parts, kern, j, r, du, dv, dq)
            g = strain_pair(visc, g, vel_visc, j, ai, bi, ci, mj, dwx, dwy, dwz, three_d)
            conc = concentration_pair(susp, conc, parts, kern, j, r)
        drho[i] = d
        drho[i] += diffusion_rate(diffusion, dd)
        xsph_store(xsph, s, movable[i], out, i)
        strain_store(visc, g, rho[i], out, i)
        concentration_store(susp, conc, parts.mat[i], out, i)


@njit(cache=True, parallel=True, error_model="numpy")
def stress_pass(parts, eos, visc, turb, soil, susp, out):
    """Pressure (eq. 10) and, with viscous stress, mu* (eq. 8 with the effects' laws) and
    tau = mu* eps (eq. 5), stored divided by rho^2 as eq. 3 uses them."""
    n = parts.rho.size
    for b in prange(blocks(n)):
        stress_block(b * BLOCK, min(n, (b + 1) * BLOCK), parts, eos, visc, turb, soil, susp, out)


@njit(cache=True, error_model="numpy", _nrt=False)
def stress_block(start, stop, parts, eos, visc, turb, soil, susp, out):
    rho, mat, p, p_rho2 = parts.rho, parts.mat, out.p, out.p_rho2
    for i in range(start, stop):
        pi = pressure(eos, rho[i], mat[i])
        inv2 = 1.0 / (rho[i] * rho[i])
        p[i] = pi
        p_rho2[i] = pi * inv2
        stress_store(visc, turb, soil, susp, parts, out, i, pi, inv2)


@njit(cache=True, parallel=True, error_model="numpy")
def momentum_pass(parts, lists, kern, gravity, kgc, visc, stress, rep, out):
    """Momentum, eq. 3 (momentum_block)."""
    n = lists.spread.size
    for b in prange(blocks(n)):
        momentum_block(b * BLOCK, min(n, (b + 1) * BLOCK), parts, lists, kern, gravity, kgc, visc, stress, rep,
                       out)


@njit(cache=True, error_model="numpy", _nrt=False)
def momentum_block(start, stop, parts, lists, kern, gravity, kgc, visc, stress, rep, out):
    """Momentum, eq. 3 with sigma = -p I + tau (eq. 4):
    dv_i/dt = sum_j m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2) . grad_i W_ij + f_i / rho_i,
    for the particles spread[start:stop] flagged needs_acc (fluid, and walls whose force is
    wanted). A wall particle sums only its pairs with fluid and soil, so m a is the force
    they exert on it; the safety net of physics/walls/repulsion acts between fluid and wall
    particles; the body force on movable particles only."""
    pos, mass, movable = parts.pos, parts.mass, parts.movable
    h, sigma, three_d = kern.h, kern.sigma, kern.three_d
    pair_start, pair_count, pairs, spread = lists
    p_rho2, acc, corr = out.p_rho2, out.acc, out.corr
    for k in range(start, stop):
        i = spread[k]
        if not parts.needs_acc[i]:
            acc[i, 0] = acc[i, 1] = acc[i, 2] = 0.0
            continue
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        pi = p_rho2[i]
        wall_i = not movable[i]
        a = (0.0, 0.0, 0.0)
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            rx, ry, rz, r2 = separation(xi, yi, zi, pos, j, three_d)
            if wall_i and not movable[j]:
                continue
            r = math.sqrt(r2)
            a = repulsion_force(rep, parts, i, j, wall_i, rx, ry, rz, r2, three_d, a)
            f = mass[j] * dw_dr(r, h, sigma) / r
            dwx, dwy, dwz = f * rx, f * ry, f * rz
            a = pressure_force(kgc, corr, i, j, pi, p_rho2[j], dwx, dwy, dwz, three_d, a)
            a = viscous_force(visc, stress, parts, out, i, j, rx, ry, rz, dwx, dwy, dwz, three_d, a)
        if movable[i]:
            a = add_body_force(gravity, a)
        ax, ay, az = a
        acc[i, 0] = ax
        acc[i, 1] = ay
        acc[i, 2] = az
