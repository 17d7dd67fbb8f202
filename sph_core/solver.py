"""The SPH solver: builds a scene's particles and the step from the effects it names."""
from __future__ import annotations

import time

import numba
import numpy as np

from sph_core.effects import BY_NAME, ParticleFields, active_fields, effect_records
from sph_core.integrator import drift, kick, stable_dt
from sph_core.bundles import KernelParams, ParticleArrays
from sph_core.interactions import momentum_pass, rates_pass, stress_pass
from sph_core.kernel import normalisation
from sph_core.neighbours import NeighbourLists, any_outside
from sph_core.particles import STATE, hydrostatic_start, scene_particles, wall_groups
from sph_core.physics.damping.zone import damp_velocities
from sph_core.physics.declare import SetUp
from sph_core.physics.eos.tait import tait_for, velocity_scale
from sph_core.physics.gradient_correction.bonet_lok import correction_pass
from sph_core.physics.shifting.fickian import apply_shift, shift_pass
from sph_core.physics.suspension.chezy import SOIL, WATER, phase_labels
from sph_core.physics.wall_stress.extrapolated import ExtrapolatedWallStress, stress_gradient_pass
from sph_core.physics.walls.generalised import FluidWalls, no_slip_pass, wall_pressure_pass, wall_strain_pass
from sph_core.physics.walls.repulsion import Repulsion
from sph_core.scene import Scene
from sph_core.sources import Jets
from sph_core.threads import ThreadTuner, tuning_on
from sph_core.walls import WallGroups


DT_COLLAPSE = 1e-6  # a step below this share of the solver's first is a blow-up under way


class SimulationError(RuntimeError):
    """The state became non-finite or its time step collapsed; outputs written so far are kept."""


class OwnedRows:
    """The first n rows of a particle set's arrays (a rank's owned particles)."""

    def __init__(self, p, n: int):
        self.pos, self.mass, self.group = p.pos[:n], p.mass[:n], p.group[:n]


class Solver:
    """Weakly compressible SPH (seed sec. 2) for one scene.

    set_group_motion drives wall groups from outside between steps, set_source_speed the jets;
    step() advances by one adaptive time step (eq. 17); advance_to() lands on a time;
    save_state / restore_state give back exactly where it was."""

    def __init__(self, scene: Scene, comm=None):
        """comm: an MPI communicator of several ranks to share the scene over (sph_core.distributed)."""
        self.scene = scene
        self.dim = scene.dim
        self.h = scene.support * scene.dx
        self.kernel = KernelParams(self.h, normalisation(scene.dim, self.h), True if scene.dim == 3 else None)
        self.particles = p = scene_particles(scene)
        self.groups = wall_groups(scene)
        rho0 = np.array([m.rho0 for m in scene.materials])
        self.v_max, self.v_max_source = velocity_scale(scene, p, self.groups)
        self.eos = tait_for(rho0, self.v_max, mach=scene.mach)
        g = scene.effects["gravity"]["g"] + (0.0,) * (3 - self.dim) if "gravity" in scene.effects else (0.0,) * 3
        self.fx = effect_records(scene, SetUp(scene, self.h, self.eos, self.v_max, g))
        several_rho0 = np.unique(rho0[p.mat[p.group < 0]]).size > 1  # e.g. water and soil
        if scene.hydrostatic_level is not None:
            hydrostatic_start(p, self.eos, scene, g[self.dim - 1])
        generalised = bool((p.group >= 0).any()) and scene.wall_model == "generalised"
        self.generalised_walls = generalised
        self.no_slip = self.fx.viscosity is not None and generalised
        variable_mu = any(BY_NAME[name].variable_viscosity for name in scene.effects)
        self.fluid_walls = FluidWalls(scene.dx ** scene.dim) if generalised and (several_rho0 or variable_mu) else None
        self.extrapolated_stress = self.no_slip and scene.wall_stress == "extrapolated"
        # walls take density and strain from the fluid, not from the rates pass; with the
        # suspension model they still need their concentration
        self.walls_from_fluid = generalised and self.fx.suspension is None
        r_wall = scene.wall_repulsion * scene.dx
        self.repulsion = Repulsion(r_wall * r_wall, self.v_max ** 2)
        self.halo = None  # sph_core.distributed.halo: this rank's owned particles and ghosts
        if comm is not None:  # what was decided above saw the whole set; what follows holds this rank's share
            from sph_core.distributed.halo import Halo

            self.halo = Halo(comm, p, scene, self.h * (1.0 + scene.skin))
        self.fields = ParticleFields(active_fields(scene, self.no_slip, self.extrapolated_stress), p.n)
        lo, hi = scene.domain
        # with generalised walls every pass reads only the fluid around a wall particle (the
        # rates pass's wall sums over walls are rewritten by the wall passes or add zeros)
        self.neighbours = nb = NeighbourLists(lo, hi, self.h, scene.skin, p.n, self.dim, generalised, scene.source)
        self.walls = WallGroups(scene, self.groups)
        self.walls.place(p)
        self.jets = Jets(scene, self.groups)
        self.removed = 0  # fluid particles taken out after leaving the domain
        self._domain = (np.asarray(lo, float), np.asarray(hi, float))
        self.t = 0.0
        self.steps = 0
        self.first_dt = None  # the first step of eq. 17 this solver took [s], for DT_COLLAPSE
        self.tuner = ThreadTuner(numba.get_num_threads()) if tuning_on() else None  # sph_core.threads
        if self.halo is not None:
            self.halo.start(self)
        else:
            self._update_lists()
        self._rates()
        self._acceleration()

    # --- driven from outside ----------------------------------------------------
    def group_index(self, name: str) -> int:
        return self.walls.index(name)

    def set_group_motion(self, name: str, velocity=None, omega=None) -> None:
        """Velocity of the group's pivot [m/s] and angular velocity [rad/s] (a number about z
        in 2D), held until set again."""
        self.walls.set_motion(name, velocity, omega)
        self.walls.place(self.particles)

    def set_source_speed(self, name: str, speed: float) -> None:
        """Jet speed [m/s] along the source's direction, held until set again."""
        self.jets.set_speed(name, speed)

    def want_force(self, name: str) -> None:
        """Compute accelerations of this group's particles, so group_forces() is exact."""
        p = self.particles
        p.needs_acc |= p.group == self.group_index(name)
        self._acceleration()

    # --- state ------------------------------------------------------------------
    def save_state(self) -> dict:
        """A copy of everything the next steps depend on, for restore_state (on several ranks: the
        whole set, its arrays gathered on rank 0 when called: Halo.gathered_state)."""
        if self.halo is not None:
            return self.halo.gathered_state(self)
        p = self.particles
        state = {name: getattr(p, name).copy() for name in STATE}
        state |= self.fields.state() | self.neighbours.state() | self.walls.state()
        state["source_speed"] = self.jets.speed.copy()
        state["t"], state["steps"], state["removed"] = self.t, self.steps, self.removed
        state["last_reorder"] = self.neighbours.last_reorder
        return state

    def restore_state(self, state: dict) -> None:
        if self.halo is not None:
            self.halo.restore(self, state)
            return
        p = self.particles
        for name in STATE:
            setattr(p, name, state[name].copy())
        self.fields.restore(state, p.n)
        self.walls.restore(state)
        if "source_speed" in state:
            self.jets.speed = state["source_speed"].copy()
        self.t, self.steps, self.removed = state["t"], state["steps"], state["removed"]
        self.neighbours.restore(state, p, self.steps)

    def sort(self) -> None:
        """Re-key, re-sort and rebuild the neighbour lists after positions were set from outside."""
        self.neighbours.update(self.particles, self.steps, self.fields)

    # --- the step ---------------------------------------------------------------
    def arrays(self) -> ParticleArrays:
        p = self.particles
        return ParticleArrays(p.pos, p.vel, p.rho, p.mass, p.mat, p.group, p.movable, p.needs_acc)

    def pair_lists(self):
        """The neighbour lists as the pair passes take them (interactions.PairLists)."""
        return self.neighbours.lists()

    def _remove_escaped(self) -> None:
        """Fluid particles outside the domain leave the particle set (as DualSPHysics excludes
        them): a particle thrown over or through a wall would otherwise fall for ever and
        crowd the edge cells of the grid. Counted in `removed`."""
        p, (lo, hi) = self.particles, self._domain
        if not any_outside(p.pos, p.movable, lo, hi):
            return
        x = p.pos[:, : self.dim]
        keep = ~(p.movable & np.any((x < lo) | (x > hi), axis=1))
        self.removed += int(keep.size - keep.sum())
        for name in STATE:
            setattr(p, name, getattr(p, name)[keep])
        self.fields.keep(keep)
        self.neighbours.keep(keep)

    def _update_lists(self) -> None:
        """After the drift: escaped particles out, then the neighbour lists (on several ranks
        also migration and ghosts)."""
        if self.halo is not None:
            self.halo.update(self, self.steps)
        else:
            self._remove_escaped()
            self.neighbours.update(self.particles, self.steps, self.fields)

    def _refresh(self, *names) -> None:
        """On several ranks: the ghosts' copies of these arrays from their owners."""
        if self.halo is not None:
            self.halo.refresh(self, names)

    def _rates(self) -> None:
        """drho/dt (eq. 2), XSPH (eq. 13) and strain rate (eq. 7) at the current state."""
        parts, lists, out = self.arrays(), self.pair_lists(), self.fields.bundle()
        vel_visc = parts.vel
        if self.no_slip:
            no_slip_pass(parts, lists, self.kernel, self.walls.motion(), out)
            self._refresh("vel_visc")
            vel_visc = out.vel_visc
        fx = self.fx
        rates_pass(parts, lists, self.kernel, fx.xsph, fx.density_diffusion, fx.viscosity, fx.suspension,
                   self.walls_from_fluid, vel_visc, out)
        if self.no_slip:
            self._refresh("strain")
            wall_strain_pass(parts, lists, self.kernel, out)

    def _acceleration(self) -> None:
        """Pressure, stresses and the eq. 3 acceleration at the current state."""
        parts, lists, out, kern, fx = self.arrays(), self.pair_lists(), self.fields.bundle(), self.kernel, self.fx
        stress_pass(parts, self.eos, fx.viscosity, fx.turbulence, fx.soil, fx.suspension, out)
        self._refresh("p", "p_rho2", "tau_rho2", "mu_eff")
        if self.generalised_walls:
            wall_pressure_pass(parts, lists, kern, self.eos, fx.gravity, self.walls.motion(), self.fluid_walls,
                               fx.viscosity, out)
            self._refresh("rho", "mass", "p", "p_rho2", "tau_rho2", "mu_eff")
        if fx.gradient_correction is not None:
            correction_pass(parts, lists, kern, fx.gradient_correction, out)
            self._refresh("corr")
        stress = None
        if self.extrapolated_stress:
            stress_gradient_pass(parts, lists, kern, out)
            self._refresh("stress_grad")
            stress = ExtrapolatedWallStress(out.stress_grad)
        momentum_pass(parts, lists, kern, fx.gravity, fx.gradient_correction, fx.viscosity, stress, self.repulsion,
                      out)

    def owned(self) -> int:
        """How many of the particle arrays' rows this rank owns (all of them on one rank)."""
        return self.particles.n if self.halo is None else self.halo.n_own

    def stable_dt(self) -> float:
        p, f, n = self.particles, self.fields, self.owned()
        dt = stable_dt(f.acc[:n], f.mu_eff[:n], p.rho[:n], p.movable[:n], self.h, self.eos.c, self.fx.viscosity is not None)
        return dt if self.halo is None else self.halo.min(dt)

    def step(self, dt: float | None = None) -> float:
        """One kick-drift-kick step (sec. 2.7, see integrator.py), of the eq. 17 size
        unless dt is given; on the thread count the tuner chooses (sph_core.threads)."""
        if self.tuner is None:
            return self._step(dt)
        outside = numba.get_num_threads()  # what the caller set, for whatever runs between steps
        self.tuner.poll()
        numba.set_num_threads(self.tuner.threads)
        try:
            t0 = time.perf_counter()
            dt = self._step(dt)
            self.tuner.record(time.perf_counter() - t0)
        finally:
            numba.set_num_threads(outside)
        return dt

    def _step(self, dt: float | None) -> float:
        p, f, fx, walls = self.particles, self.fields, self.fx, self.walls
        if dt is None:
            dt = self.stable_dt()
        kick(p.vel, f.acc, p.movable, dt)
        if walls.moving.any():
            walls.set_velocities(self.t + 0.5 * dt)
            walls.place(p)
        self._refresh("vel")
        self._rates()
        drift(p.pos, p.vel, p.rho, f.drho, f.xsph_dv, p.movable, p.mat, self.eos.rho0, dt, fx.xsph)
        if walls.moving.any():
            walls.move(dt)
            walls.place(p)
        self._update_lists()
        # acc is dead until _acceleration: the shift's buffer. The shift (at most 0.1 dx) is not
        # sorted again: a pair it brings within h is missed for a step, in the kernel's last 0.2 dx
        if fx.shifting is not None:
            shift_pass(self.arrays(), f.vel_visc if self.no_slip else p.vel, self.pair_lists(), self.kernel,
                       fx.shifting, dt, f.acc, f.shift_dv)
            apply_shift(p.pos, p.vel, f.acc, f.shift_dv, p.movable)
            self._refresh("pos", "vel")
        self._acceleration()
        kick(p.vel, f.acc, p.movable, dt)
        if fx.damping is not None:
            damp_velocities(p.pos, p.vel, p.movable, fx.damping, dt)
        if self.jets.names:
            self.jets.impose(p, f.acc, walls.disp)
        self.t += dt
        self.steps += 1
        return dt

    def advance_to(self, t_end: float, on_step=None, max_steps: int | None = None,
                   before_step=None, stop=None) -> None:
        """Step until t_end exactly (the last two steps share what remains), until
        max_steps steps have been taken or until stop() is true; before_step(solver, dt) and
        on_step(solver), if given, are called around each step."""
        tol = 1e-12 * max(1.0, abs(t_end))
        taken = 0
        while t_end - self.t > tol and (max_steps is None or taken < max_steps) and not (stop and stop()):
            remaining = t_end - self.t
            dt = self.stable_dt()
            self.first_dt = self.first_dt or dt
            if not dt >= DT_COLLAPSE * self.first_dt:
                raise SimulationError(self.collapse(dt))
            if remaining <= dt:
                dt = remaining
            elif remaining < 2.0 * dt:
                dt = 0.5 * remaining
            if before_step is not None:
                before_step(self, dt)
            self.step(dt)
            taken += 1
            if on_step is not None:
                on_step(self)
        if abs(t_end - self.t) <= tol:
            self.t = t_end

    def collapse(self, dt: float) -> str:
        """What a collapsed time step of eq. 17 says."""
        p, n = self.particles, self.owned()
        fluid = p.movable[:n]
        speed = float(np.sqrt((p.vel[:n][fluid] ** 2).sum(axis=1)).max()) if fluid.any() else 0.0
        speed = speed if self.halo is None else self.halo.max(speed)
        return (f"{self.scene.source}: the time step of eq. 17 collapsed to {dt:.3g} s at t = {self.t:.6g} s, "
                f"step {self.steps} (the first was {self.first_dt:.3g} s; fastest particle {speed:.3g} m/s): "
                "the run is blowing up")

    # --- read-outs ----------------------------------------------------------------
    def non_finite(self) -> int:
        """How many particles have a non-finite position, velocity or density."""
        p, n = self.particles, self.owned()
        ok = np.isfinite(p.pos[:n]).all(axis=1) & np.isfinite(p.vel[:n]).all(axis=1) & np.isfinite(p.rho[:n])
        bad = int(ok.size - np.count_nonzero(ok))
        return bad if self.halo is None else self.halo.sum(bad)

    def pressure(self) -> np.ndarray:
        """Pressure at the kick time (eq. 10 from rho)."""
        e, p = self.eos, self.particles
        return e.p0[p.mat] * ((p.rho / e.rho0[p.mat]) ** e.gamma - 1.0)

    def phase(self) -> np.ndarray:
        """Phase label per particle (0 water, 1 suspension, 2 soil): from the soil
        concentration and the eq. 16 thresholds with the suspension model, else from the
        material (soil = a material with a friction angle)."""
        p, susp = self.particles, self.fx.suspension
        if susp is not None:
            return phase_labels(self.fields.conc, susp.lower, susp.upper)
        soil = np.array([m.is_soil for m in self.scene.materials])
        return np.where(soil[p.mat], SOIL, WATER).astype(np.int8)

    def group_forces(self):
        """(force, moment) per wall group, (groups, 3) each, from want_force() groups."""
        if self.halo is None:
            return self.walls.forces(self.fields.acc, self.particles)
        n = self.owned()
        return tuple(self.halo.sum(a) for a in self.walls.forces(self.fields.acc[:n], OwnedRows(self.particles, n)))
