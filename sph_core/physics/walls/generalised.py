"""Generalised walls (Adami, Hu & Adams 2012), the default [boundary] walls: wall particles
take the fluid's pressure with the hydrostatic and centripetal correction, mirror the fluid's
velocity about the wall's rigid motion for the strain rate (no-slip), and carry the fluid's
strain. Each is a pass over the walls' neighbour lists (which hold only fluid)."""
import math
from typing import NamedTuple

from numba import njit, prange

from sph_core.kernel import w
from sph_core.neighbours import separation
from sph_core.physics.body_force.gravity import body_acceleration
from sph_core.physics.eos.tait import density


class FluidWalls(NamedTuple):
    """Walls that take rho0 and viscous stress from the fluid around them (wall_pressure_pass):
    on when fluids of several rho0 or a variable viscosity meet walls."""
    volume: float  # particle volume dx^dim [m^dim]


class GroupMotion(NamedTuple):
    """The rigid motion of each wall group, (groups, 3) each."""
    velocity: object  # translation of the pivot [m/s]
    omega: object  # angular velocity [rad/s]
    pivot: object  # current pivot [m]


@njit(cache=True, inline="always")
def fluid_volume_weight(pos, mass, rho, i, j, h, sigma):
    """V_j W_ij, the Shepard weight of neighbour j at wall particle i."""
    r2 = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos, j, True)[3]
    return w(math.sqrt(r2), h, sigma) * mass[j] / rho[j]


@njit(cache=True, inline="always")
def fluid_sums(pos, mass, rho, group, pair_start, pair_count, pairs, i, h, sigma, a, b):
    """Shepard sums at wall particle i over the fluid of its list: sum_f V_f W_if a_f and
    sum_f V_f W_if b_f (a, b: three columns each) and the weight sum_f V_f W_if."""
    a0 = a1 = a2 = b0 = b1 = b2 = den = 0.0
    for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
        j = pairs[slot]
        if group[j] >= 0:
            continue
        wv = fluid_volume_weight(pos, mass, rho, i, j, h, sigma)
        a0 += wv * a[j, 0]
        a1 += wv * a[j, 1]
        a2 += wv * a[j, 2]
        b0 += wv * b[j, 0]
        b1 += wv * b[j, 1]
        b2 += wv * b[j, 2]
        den += wv
    return a0, a1, a2, b0, b1, b2, den


@njit(cache=True, inline="always")
def store_six(a, i, s, scale):
    """a[i, :] = s * scale for the 6 numbers of tuple s."""
    for c in range(6):
        a[i, c] = s[c] * scale


@njit(cache=True, parallel=True, error_model="numpy")
def no_slip_pass(parts, lists, kern, motion, out):
    """Velocities the strain rate sees, into out.vel_visc: a fluid particle's own; at a wall
    particle the fluid's velocity relative to the wall, mirrored: v_w(x_i) - (v_f - v_w(x_f)),
    with v_f and x_f Shepard-interpolated from the fluid around it and v_w the wall group's
    rigid velocity field (Adami, Hu & Adams 2012, extended to rotating walls)."""
    pos, vel, rho, mass, group = parts.pos, parts.vel, parts.rho, parts.mass, parts.group
    pair_start, pair_count, pairs, spread = lists
    h, sigma = kern.h, kern.sigma
    g_velocity, g_omega, g_pivot = motion
    vel_visc = out.vel_visc
    for k in prange(spread.size):
        i = spread[k]
        g = group[i]
        if g < 0:
            for c in range(3):
                vel_visc[i, c] = vel[i, c]
            continue
        su, sv, sw, sx, sy, sz, sden = fluid_sums(pos, mass, rho, group, pair_start, pair_count, pairs, i, h,
                                                  sigma, vel, pos)
        if sden == 0.0:
            for c in range(3):
                vel_visc[i, c] = vel[i, c]
            continue
        inv = 1.0 / sden
        dx = sx * inv - g_pivot[g, 0]
        dy = sy * inv - g_pivot[g, 1]
        dz = sz * inv - g_pivot[g, 2]
        ox, oy, oz = g_omega[g, 0], g_omega[g, 1], g_omega[g, 2]
        wu = g_velocity[g, 0] + oy * dz - oz * dy
        wv_ = g_velocity[g, 1] + oz * dx - ox * dz
        ww = g_velocity[g, 2] + ox * dy - oy * dx
        vel_visc[i, 0] = vel[i, 0] - (su * inv - wu)
        vel_visc[i, 1] = vel[i, 1] - (sv * inv - wv_)
        vel_visc[i, 2] = vel[i, 2] - (sw * inv - ww)


@njit(cache=True, parallel=True, error_model="numpy")
def wall_strain_pass(parts, lists, kern, out):
    """Strain rate of wall particles as the Shepard-interpolated strain of the fluid around
    them (zero where no fluid is within h): a wall particle's own eq. 7 sum sees a truncated
    support and reports a spurious shear even in rigid motion."""
    pos, rho, mass, group = parts.pos, parts.rho, parts.mass, parts.group
    pair_start, pair_count, pairs, spread = lists
    h, sigma = kern.h, kern.sigma
    strain = out.strain
    normal, shear = strain[:, :3], strain[:, 3:]  # xx, yy, zz and xy, xz, yz
    for k in prange(spread.size):
        i = spread[k]
        if group[i] < 0:
            continue
        s0, s1, s2, s3, s4, s5, den = fluid_sums(pos, mass, rho, group, pair_start, pair_count, pairs, i, h,
                                                 sigma, normal, shear)
        store_six(strain, i, (s0, s1, s2, s3, s4, s5), 1.0 / den if den > 0.0 else 0.0)


@njit(cache=True, parallel=True, error_model="numpy")
def wall_pressure_pass(parts, lists, kern, eos, gravity, motion, mixed, visc, out):
    """Generalised wall pressure (Adami, Hu & Adams 2012, eq. 27): at a wall particle w,
    p_w = [sum_f p_f W_wf + (g - a_w) . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf
    over the fluid around it, a_w the centripetal acceleration of the wall group's rotation,
    and not below zero (no suction: a wall never pulls a splash onto itself); the wall
    density follows from the inverse of eq. 10.
    With mixed (a FluidWalls record), a wall particle takes the kernel-weighted rho0 of the
    fluid around it for its density and mass (m_w = rho_w V_w), and its tau / rho^2 and mu*
    are the Shepard-interpolated ones of the fluid: a wall of one material then holds water
    and soil alike (docs/physics.md)."""
    pos, rho, mass, group, mat = parts.pos, parts.rho, parts.mass, parts.group, parts.mat
    pair_start, pair_count, pairs, spread = lists
    h, sigma = kern.h, kern.sigma
    g_omega, g_pivot = motion.omega, motion.pivot
    p, p_rho2, tau_rho2, mu_eff = out.p, out.p_rho2, out.tau_rho2, out.mu_eff
    gx, gy, gz = body_acceleration(gravity)
    for k in prange(spread.size):
        i = spread[k]
        g = group[i]
        if g < 0:
            continue
        sp = sx = sy = sz = sden = sr0 = sv = smu = 0.0
        t0 = t1 = t2 = t3 = t4 = t5 = 0.0
        for slot in range(pair_start[i], pair_start[i] + pair_count[i]):
            j = pairs[slot]
            if group[j] >= 0:
                continue
            rx, ry, rz, r2 = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos, j, True)
            wij = w(math.sqrt(r2), h, sigma)
            if mixed is not None:
                sr0 += eos.rho0[mat[j]] * wij
                if visc is not None:
                    vw = wij * mass[j] / rho[j]
                    r2j = rho[j] * rho[j] * vw
                    t0 += tau_rho2[j, 0] * r2j
                    t1 += tau_rho2[j, 1] * r2j
                    t2 += tau_rho2[j, 2] * r2j
                    t3 += tau_rho2[j, 3] * r2j
                    t4 += tau_rho2[j, 4] * r2j
                    t5 += tau_rho2[j, 5] * r2j
                    smu += mu_eff[j] * vw
                    sv += vw
            sp += p[j] * wij
            c = rho[j] * wij
            sx += c * rx
            sy += c * ry
            sz += c * rz
            sden += wij
        if sden == 0.0:
            continue
        ox, oy, oz = g_omega[g, 0], g_omega[g, 1], g_omega[g, 2]
        dx = pos[i, 0] - g_pivot[g, 0]
        dy = pos[i, 1] - g_pivot[g, 1]
        dz = pos[i, 2] - g_pivot[g, 2]
        # omega x (omega x d)
        cx, cy, cz = oy * dz - oz * dy, oz * dx - ox * dz, ox * dy - oy * dx
        ax, ay, az = oy * cz - oz * cy, oz * cx - ox * cz, ox * cy - oy * cx
        pw = (sp + (gx - ax) * sx + (gy - ay) * sy + (gz - az) * sz) / sden
        m = mat[i]
        pw = max(pw, 0.0)
        if mixed is not None:
            r0 = sr0 / sden
            r = r0 * (pw * eos.gamma / (eos.c * eos.c * r0) + 1.0) ** (1.0 / eos.gamma)
            mass[i] = r * mixed.volume
            if visc is not None:
                store_six(tau_rho2, i, (t0, t1, t2, t3, t4, t5), 1.0 / (sv * r * r))
                mu_eff[i] = smu / sv
        else:
            r = density(eos, pw, m)
        rho[i] = r
        p[i] = pw
        p_rho2[i] = pw / (r * r)
