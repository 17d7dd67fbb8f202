"""The SPH solver as a coupled component (seed sec. 4.1 and 4.2).

Ports, from the SPH scene: for every wall group with motion = "external"
  in  <group>.velocity [m/s] (dim), <group>.omega [rad/s] (1 in 2D, 3 in 3D),
      and with an `axis`: <group>.speed [m/s] (1), the velocity along the axis
  out <group>.force [N] (dim), <group>.moment [N m] (1 or 3), <group>.displacement [m] (dim),
      and with an `axis`: <group>.axial_force [N] (1)
for every source: in <source>.jet_velocity [m/s] (1); and for every [[monitors]] entry of the
scene: out <monitor> (1) [m for surface and extent, Pa for pressure], e.g. a wave gauge's
free-surface level, to record with the coupled scene's `record` list.
Forces are what fluid and soil exert on the group (summed pair forces); in 2D they
are per metre of span and are multiplied by `span` [m], the length of ship or paddle
the section stands for. advance() subcycles with the solver's own time step and
lands exactly on t + H. Inputs are held over the macro step, or, after set_input_slopes (the
master's inputs = "extrapolate"), follow u(t) + slope (t' - t) at the middle of each sub-step
t' (the midpoint rule: second order in the sub-step). With set_output(folder) (run_cosim
calls it with <out>/<name>), particle snapshots go there at the start, at the scene's [output]
snapshot_interval (at the macro step that reaches it) and at the end.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from coupling.component import Component, ComponentError, Port
from sph_core.checkpoint import restore_solver, solver_tree, subtree
from sph_core.monitors import UNITS, Monitors
from sph_core.output import RunWriter


SPAN_MAX = 1.0e4  # [m]: the most a 2D section may stand for


class SPHComponent(Component):
    def __init__(self, solver, name: str = "sph", span: float = 1.0):
        self.solver = solver
        self.name = name
        self.span = span if solver.dim == 2 else 1.0
        self.external = [m for m in solver.scene.walls if m.kind == "external"]
        for m in self.external:
            solver.want_force(m.group)
        d, nw = solver.dim, (1 if solver.dim == 2 else 3)
        ports = []
        for m in self.external:
            g = m.group
            ports += [Port(f"{g}.velocity", "m/s", "in", d), Port(f"{g}.omega", "rad/s", "in", nw),
                      Port(f"{g}.force", "N", "out", d), Port(f"{g}.moment", "N.m", "out", nw),
                      Port(f"{g}.displacement", "m", "out", d)]
            if m.axis is not None:
                ports += [Port(f"{g}.speed", "m/s", "in", 1), Port(f"{g}.axial_force", "N", "out", 1)]
        ports += [Port(f"{s}.jet_velocity", "m/s", "in", 1) for s in solver.jets.names]
        ports += [Port(m.name, UNITS[m.kind], "out", 1) for m in solver.scene.monitors]
        self._ports = ports
        from sph_core.distributed.ranks import Ranks

        self._ranks = Ranks(solver)  # on several MPI ranks: snapshots gathered on rank 0, monitors reduced
        self._monitors = Monitors(solver) if solver.scene.monitors else None
        self._writer = None
        self._snapshots, self._last_snapshot = 0, None
        self._writes = False  # set_output called: snapshots at the start, each interval and the end
        self._next_snapshot = math.inf
        self._start, self._slopes = {}, {}
        self._started = False  # initialised or resumed: finalise then writes the last snapshot

    @property
    def time(self) -> float:
        """Current time [s]: the solver's."""
        return self.solver.t

    def particle_stats(self) -> dict:
        s, r = self.solver, self._ranks
        return {"particles": r.sum(s.owned()), "steps": s.steps, "removed": r.sum(s.removed),
                "steps_by_threads": dict(s.tuner.steps_at) if s.tuner else {}}

    def set_output(self, folder: Path) -> None:
        self._writer = RunWriter(folder, self.solver.scene.name) if self._ranks.root else None
        self._writes = True  # on every rank: snapshots are collective

    def _snapshot(self) -> None:
        """A snapshot of the whole set (gathered on rank 0 on several ranks; collective)."""
        self._ranks.snapshot(self._writer)
        self._snapshots += 1
        self._last_snapshot = self.solver.t

    def initialise(self, t0: float) -> None:
        self._started = True
        if self._writes:
            self._snapshot()
            self._next_snapshot = self.solver.t + (self.solver.scene.snapshot_interval or math.inf)

    @property
    def snapshots(self) -> int:
        return self._snapshots

    def checkpoint(self) -> dict:
        """The solver's state (sph_core.checkpoint.solver_tree) and the snapshot writer's (on
        several ranks the arrays are gathered on rank 0 as write_tree writes them)."""
        tree = {f"solver/{k}": v for k, v in solver_tree(self.solver).items()}
        if self._writer is not None:
            tree.update({f"writer/{k}": np.asarray(v, dtype=float) for k, v in self._writer.records().items()})
            tree["next_snapshot"] = self._next_snapshot
        return tree

    def resume(self, state: dict, start_time: float) -> None:
        restore_solver(self.solver, subtree(state, "solver"), f"checkpoint of component {self.name!r}")
        self._started = True
        if self._writes:
            writer = subtree(state, "writer")
            if self._writer is not None:
                self._writer.restore(writer)
            self._snapshots = int(writer["snapshots"][0])
            last = float(writer["last_snapshot"][0])
            self._last_snapshot = None if math.isnan(last) else last
            self._next_snapshot = state["next_snapshot"]

    def ports(self) -> list[Port]:
        return list(self._ports)

    def set_inputs(self, values) -> None:
        self.check_input_names(values)
        self._start = dict(values)
        self._slopes = {}
        self._apply(values)

    def set_input_slopes(self, slopes) -> None:
        """d/dt of each input [unit/s] over the coming macro step, from the value set_inputs gave."""
        self.check_input_names(slopes)
        self._slopes = {k: np.asarray(v, dtype=float) for k, v in slopes.items() if np.any(np.asarray(v) != 0.0)}

    def _apply(self, values) -> None:
        s = self.solver
        for key, v in values.items():
            target, quantity = key.split(".", 1)
            v = np.atleast_1d(np.asarray(v, dtype=float))
            if quantity == "jet_velocity":
                s.set_source_speed(target, float(v[0]))
            elif quantity == "velocity":
                s.set_group_motion(target, velocity=v[: s.dim])
            elif quantity == "omega":
                s.set_group_motion(target, omega=v)
            elif quantity == "speed":
                axis = np.array(self._motion(target).axis[: s.dim])
                s.set_group_motion(target, velocity=float(v[0]) * axis)

    def _motion(self, group: str):
        return next(m for m in self.external if m.group == group)

    def advance(self, t: float, dt: float) -> None:
        s = self.solver
        self.check_advance_time(t)
        if self._slopes:
            def inputs_at_midpoint(solver, h):
                tau = solver.t + 0.5 * h - t
                self._apply({k: np.asarray(self._start[k], dtype=float) + g * tau for k, g in self._slopes.items()})
            s.advance_to(t + dt, before_step=inputs_at_midpoint)
        else:
            s.advance_to(t + dt)
        bad = s.non_finite()
        if bad:
            raise ComponentError(f"component {self.name!r}: non-finite state at t = {s.t:.6g} s "
                                 f"(step {s.steps}): {bad} particles")
        if self._writes and s.t >= self._next_snapshot - 1e-9:
            self._snapshot()
            self._next_snapshot += s.scene.snapshot_interval

    def finalise(self) -> None:
        if self._started and self._writes and self._last_snapshot != self.solver.t:
            self._snapshot()

    def get_outputs(self) -> dict:
        s = self.solver
        force, moment = s.group_forces()
        out = {}
        for m in self.external:
            k = s.group_index(m.group)
            f = force[k, : s.dim] * self.span
            out[f"{m.group}.force"] = f
            out[f"{m.group}.moment"] = moment[k, 2:3] * self.span if s.dim == 2 else moment[k] * self.span
            out[f"{m.group}.displacement"] = s.walls.disp[k, : s.dim].copy()
            if m.axis is not None:
                out[f"{m.group}.axial_force"] = float(np.dot(f, m.axis[: s.dim]))
        if self._monitors is not None:
            out.update(self._monitors.scene_values())  # collective
        return out

    def save_state(self):
        return self.solver.save_state()

    def restore_state(self, state) -> None:
        self.solver.restore_state(state)


def scene_path(scene: str, base_dir: Path) -> Path:
    """An SPH component's scene file: `scene` as given, relative to the coupled scene's folder."""
    path = Path(scene)
    return path if path.is_absolute() else Path(base_dir) / path


def sph_scene(table, base_dir: Path):
    """(the SPH scene, span) of an sph component's table: scene (SPH TOML, relative to the
    coupled scene), span [m] (2D: out-of-plane length the section stands for), dx [m]
    (optional override), vtk (also write the snapshots as ParaView files; default: the SPH
    scene's [output] vtk), set (a table of dotted paths into the SPH scene and their values,
    sph_core.overrides). The scene is loaded and checked, not built."""
    from sph_core.overrides import set_table
    from sph_core.scene import load_scene

    path = scene_path(table.string("scene"), base_dir)
    span = table.number("span", 1.0, positive=True, max=SPAN_MAX, unit="m", why="the longest ship is 460 m")
    dx = table.number("dx", None, positive=True)
    vtk = table.boolean("vtk", False)
    return load_scene(path, set_table(table)).with_overrides(dx=dx, vtk=vtk or None), span


def make_sph(name: str, table, base_dir: Path) -> SPHComponent:
    """[components.<name>] type = "sph": the component of sph_scene(table), its solver built."""
    from sph_core.distributed import world
    from sph_core.solver import Solver

    scene, span = sph_scene(table, base_dir)
    return SPHComponent(Solver(scene, world()), name=name, span=span)
