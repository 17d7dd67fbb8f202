"""Running a scene: stepping with progress, monitors, snapshots and a summary."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from tqdm import tqdm

from sph_core.atomic import atomic_write_json, remove_temporaries
from sph_core.checkpoint import CHECKPOINT, CheckpointClock, read_checkpoint, stopped_status, write_checkpoint
from sph_core.distributed.ranks import Quiet, Ranks
from sph_core.interrupt import Interrupted, failure_status
from sph_core.monitors import Monitors
from sph_core.output import RunWriter
from sph_core.runlog import RunLog, peak_rss_bytes
from sph_core.scene import Scene
from sph_core.schema import UsageError
from sph_core.solver import SimulationError, Solver

SNAPSHOTS_PER_RUN = 10  # default snapshot count when a scene gives no interval
SAMPLES_PER_RUN = 400  # default monitor sample count
SAME_TIME = 1e-9  # times closer than this fraction of end_time are one output time


def next_output(k: int, t: float, interval: float, t_end: float) -> int:
    """The first k' >= k whose output time k' * interval lies after t (up to round-off)."""
    while t >= k * interval - SAME_TIME * t_end:
        k += 1
    return k


def run_scene(scene: Scene, out: str | Path, *, max_steps: int | None = None,
              progress: bool = True, solver: Solver | None = None, resume: bool = False,
              checkpoint_every: float | None = None, stop=None, on_progress=None) -> dict:
    """Run `scene` to its end_time (or max_steps steps) writing to `out`; returns the
    summary also saved as out/run.json. At every snapshot, every `checkpoint_every` wall
    seconds (default: the scene's, else CHECKPOINT_EVERY_S), after max_steps and when stop()
    turns true (a sph_core.interrupt.StopRequest: it then raises Interrupted) the state goes to
    out/checkpoint.h5; with `resume` the run goes on from there (same scene, a later end time
    allowed), its time series and snapshots continued, bit for bit as if it had not stopped (to a
    later end time: where the scene sets its output intervals, which otherwise scale with it).
    on_progress(t, end_time), if given, is called at every monitor sample (kolk sweep's progress)."""
    t_start = time.perf_counter()
    out = Path(out)
    checkpoint = out / CHECKPOINT
    if resume and not checkpoint.is_file():
        raise UsageError(f"{out}: --resume: no {CHECKPOINT} there (a run writes it at each snapshot)")
    solver = solver or Solver(scene)
    ranks = Ranks(solver)  # on several MPI ranks rank 0 writes; the others step with it
    monitors = Monitors(solver)  # at the start's state: scour is measured from the start's bed
    records = read_checkpoint(checkpoint, solver) if resume else None
    if resume and solver.t > scene.end_time * (1 + SAME_TIME):
        raise UsageError(f"{out}: --resume: the checkpoint is at t = {solver.t:.6g} s, past the end time "
                         f"{scene.end_time:g} s (--until)")
    t_built = time.perf_counter()
    n = ranks.sum(solver.owned())
    if ranks.root:
        remove_temporaries(out)
    log = RunLog(out, scene.source, append=resume) if ranks.root else Quiet()
    log.info("built %d particles in %.2f s; effects: %s%s", n, t_built - t_start,
             ", ".join(scene.effects) or "none", ranks.note())
    writer = RunWriter(out, scene.name, monitors.units()) if ranks.root else Quiet()
    t_end = scene.end_time
    snap_dt = scene.snapshot_interval or t_end / SNAPSHOTS_PER_RUN
    mon_dt = scene.monitor_interval or t_end / SAMPLES_PER_RUN
    summary = {"scene": scene.name, "source": scene.source, "particles": n, "steps": 0,
               "sim_time": 0.0, "wall_s": 0.0, "build_s": t_built - t_start, "out": str(out),
               "v_max": solver.v_max, "v_max_source": solver.v_max_source,
               "speed_of_sound": solver.eos.c, "status": "running"}
    bar = tqdm(total=t_end, unit="s", disable=not (progress and ranks.root), file=sys.stderr, mininterval=0.5,
               bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
    last_dt = solver.stable_dt()
    k_snap = k_mon = 1  # output times are k * interval, not sums of intervals (no drift)

    def sample() -> None:
        writer.sample(solver.t, monitors.values(last_dt))  # collective

    def snapshot() -> None:
        nonlocal last_snapshot
        ranks.snapshot(writer)
        last_snapshot = solver.t

    last_snapshot = None
    if records is None:
        sample()
        snapshot()
    else:
        last_snapshot = float(records["last_snapshot"][0])
        writer.restore(records)
        k_snap, k_mon = (next_output(max(1, int(solver.t / dt) - 1), solver.t, dt, t_end) for dt in (snap_dt, mon_dt))
        summary["resumed_from"] = solver.t
        log.info("resumed from %s at t = %.6g s, step %d", checkpoint, solver.t, solver.steps)
        bar.update(solver.t)
    clock = CheckpointClock(checkpoint_every if checkpoint_every is not None else scene.checkpoint_every)
    stop = ranks.agreed(stop or (lambda: False))

    def save():
        writer.flush()
        write_checkpoint(checkpoint, solver, writer.records())  # collective on several ranks
        clock.mark()

    t_loop = time.perf_counter()
    steps0 = solver.steps
    failure = None
    try:
        while solver.t < t_end and (max_steps is None or solver.steps - steps0 < max_steps) and not stop():
            next_snap, next_mon = k_snap * snap_dt, k_mon * mon_dt
            target = min(next_snap, next_mon, t_end)
            if t_end - target <= SAME_TIME * t_end:
                target = t_end  # an output time that is the end up to round-off
            left = None if max_steps is None else max_steps - (solver.steps - steps0)
            solver.advance_to(target, max_steps=left, stop=stop)
            if solver.t < target:  # stopped between output times: nothing to sample
                break
            last_dt = solver.stable_dt()
            sample()
            bad = solver.non_finite()
            if bad:
                raise SimulationError(f"{scene.source}: non-finite state at t = {solver.t:.6g} s, "
                                      f"step {solver.steps}: {bad} particles")
            k_mon = next_output(k_mon, solver.t, mon_dt, t_end)
            if solver.t >= next_snap - SAME_TIME * t_end or solver.t >= t_end:
                snapshot()
                k_snap = next_output(k_snap, solver.t, snap_dt, t_end)
                save()
                log.info("t = %.6g s, %d steps, dt = %.3g s, wall %.1f s", solver.t, solver.steps - steps0,
                         last_dt, time.perf_counter() - t_loop)
            elif ranks.first(clock.due()):
                save()
            wall = time.perf_counter() - t_loop
            bar.set_postfix_str(f"steps={solver.steps} dt={last_dt:.2e} "
                                f"{n * (solver.steps - steps0) / max(wall, 1e-9):.3g} p-steps/s",
                                refresh=False)
            bar.update(min(solver.t, t_end) - bar.n)
            if on_progress is not None:
                on_progress(solver.t, t_end)
        if solver.t < t_end:
            save()
            if stop():
                raise Interrupted(getattr(stop, "signum", None), solver.t, out)
            summary["status"] = stopped_status(solver.t, f"after {solver.steps - steps0} steps (--steps)")
        else:
            summary["status"] = "finished"
    except BaseException as e:
        failure = e
        summary["status"] = failure_status(e, solver.t)
        raise
    finally:
        bar.close()
        wall = time.perf_counter() - t_loop
        steps = solver.steps - steps0
        writer.flush()
        together = ranks.together(failure)  # every rank is here, so collective calls are safe
        if last_snapshot != solver.t and together:
            snapshot()
        summary.update(steps=steps, sim_time=solver.t, wall_s=wall,
                       particles_removed=ranks.sum(solver.removed) if together else solver.removed,
                       particle_steps_per_s=n * steps / wall if wall > 0 else 0.0,
                       peak_rss_bytes=ranks.max(peak_rss_bytes()) if together else peak_rss_bytes(),
                       snapshots=writer.n_snapshots, **(ranks.summary() if together else {}))
        if ranks.root:
            atomic_write_json(out / "run.json", summary)
        log.info("%s: %d steps to t = %.6g s in %.2f s stepping (%.3g particle-steps/s), "
                 "peak memory %.0f MB", summary["status"], steps, solver.t, wall,
                 summary["particle_steps_per_s"], summary["peak_rss_bytes"] / 1e6)
        if solver.tuner is not None:
            from sph_core.threads import layer_note

            log.info("%s; steps at each thread count: %s", layer_note(), solver.tuner.steps_at)
        log.close()
    return summary
