"""A sweep run on Dask distributed: every variant checked before any starts, then one task per
variant on a local cluster (workers x numba threads within the machine's cores) or on the
cluster a scheduler address names; DIR/sweep.json keeps each variant's values, command and
status, so a sweep started again skips what finished and resumes what was interrupted."""
from __future__ import annotations

import json
import logging
import math
import os
import signal
import sys
import time
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from coupling.sweep.plan import Plan, Variant
from coupling.sweep.worker import TOPIC, run_variant
from sph_core.atomic import atomic_write_json
from sph_core.checkpoint import CHECKPOINT, read_names
from sph_core.interrupt import SIGNALS, StopRequest
from sph_core.schema import SceneError, UsageError
from sph_core.threads import cores as machine_cores

SWEEP_FILE = "sweep.json"  # DIR/sweep.json, read by coupling.report.sweep
KIND = "kolk-sweep"
VERSION = 1
GEOMETRY_CHECK_MAX = 2_000_000  # particles: up to this many, a variant's blocks are built to check them
SAME_END = 1e-9  # relative: a run that reached the end time up to round-off is finished


@dataclass
class Job:
    variant: Variant
    argv: list[str]  # of kolk run, as the worker runs it
    command: list[str]  # the same as one plain `kolk` command line, for sweep.json
    estimate: dict  # sph_core.preflight's totals
    action: str  # "run", "resume" or "skip"
    status: str = "pending"
    wall_s: float | None = None


def _state(folder: Path) -> tuple[str, float]:
    """("none" | "checkpoint" | "files", the end time a finished run there reached, else -inf)."""
    reached = -math.inf
    try:
        summary = json.loads((folder / "run.json").read_text())
        if summary.get("status") == "finished":
            reached = float(summary.get("sim_time", -math.inf))
    except (OSError, ValueError, TypeError, AttributeError):
        pass
    if (folder / CHECKPOINT).is_file():
        return "checkpoint", reached
    return ("files" if any((folder / n).exists() for n in ("run.json", "timeseries.h5")) else "none"), reached


def _wall(folder: Path) -> float | None:
    """The wall time run.json records for the run in folder, if any."""
    try:
        return float(json.loads((folder / "run.json").read_text())["wall_s"])
    except (OSError, ValueError, TypeError, KeyError):
        return None


def _action(folder: Path, run, overwrite: bool) -> str:
    """What a variant's folder asks for: "run" (afresh), "resume" or "skip" (finished), judged by
    its checkpoint's fingerprints (the scene and values it was written for) and run.json."""
    state, reached = _state(folder)
    if state == "none" or overwrite:
        return "run"
    end = run.end_time
    if state == "checkpoint":
        stored = read_names(folder / CHECKPOINT, run.fingerprints)
        if stored != run.fingerprints:
            raise UsageError(f"{folder}: holds a run of another scene or other values (its checkpoint's fingerprint "
                             "differs); --overwrite runs the variant again there, or give another --out")
    elif reached == -math.inf:
        return "run"  # a run that failed or stopped without a checkpoint: nothing to go on from
    if reached > end + SAME_END * max(1.0, abs(end)):
        raise UsageError(f"{folder}: holds a run to t = {reached:g} s, past this sweep's end {end:g} s; "
                         "--overwrite runs it again to the end asked for")
    if reached >= end - SAME_END * max(1.0, abs(end)):
        return "skip"
    return "resume" if state == "checkpoint" else "run"


def check(plan: Plan, out: Path, options: list[str], overwrite: bool) -> list[Job]:
    """Every variant checked as `kolk run` checks it (sph_core.preflight included), and its
    particles built where they are few, before any starts; a problem is a one-line error naming
    the variant. Nothing in the variant folders is touched."""
    from coupling.cli import parser
    from coupling.cli_run import prepare
    from sph_core.particles import scene_particles

    jobs = []
    for v in plan.variants:
        folder = out.absolute() / v.name
        try:
            argv = v.argv(plan.scene.absolute(), folder, options)
            held = ["--overwrite"] if _state(folder)[0] != "none" else []  # accepted here; prepare removes nothing
            run = prepare(parser().parse_args([*argv, *held]))
            if run.total["particles"] <= GEOMETRY_CHECK_MAX:
                for scene in run.scenes:
                    scene_particles(scene)  # the blocks at this dx: inside the domain, clear of walls
            action = _action(folder, run, overwrite)
        except SystemExit:
            raise UsageError(f"variant {v.name}: not a valid `kolk run` command line (see above)") from None
        except SceneError as e:
            raise type(e)(f"variant {v.name}: {' '.join(str(e).split())}") from None
        flags = {"resume": ["--resume"], "run": held, "skip": []}
        job = Job(v, [*argv, *flags[action]], ["kolk", *argv], run.total, action)
        if action == "skip":
            job.status, job.wall_s = "finished", _wall(folder)
        jobs.append(job)
    return jobs


def _record(out: Path, plan: Plan, jobs: list[Job], info: dict) -> None:
    variants = [{"name": j.variant.name, "folder": j.variant.name, "values": j.variant.values,
                 "member": j.variant.member, "command": j.command,
                 "particles": j.estimate["particles"], "status": j.status, "wall_s": j.wall_s} for j in jobs]
    atomic_write_json(out / SWEEP_FILE, {"kind": KIND, "version": VERSION, "scene": str(plan.scene),
                                         "source": plan.source, "keys": plan.keys, "zip": plan.zip,
                                         "ensemble": plan.ensemble, **info, "variants": variants})


def _workers(jobs: list[Job], workers: int | None, threads: int | None, scheduler: str | None) -> tuple[int, int]:
    """(workers, numba threads per worker), checked against the machine's cores and memory."""
    for option, value in (("--workers", workers), ("--threads-per-worker", threads)):
        if value is not None and value < 1:
            raise UsageError(f"{option} = {value}: must be >= 1")
    if scheduler is not None:
        return workers or 0, threads or 1
    from sph_core.preflight import physical_memory

    cores = machine_cores()
    todo = [j for j in jobs if j.action != "skip"]
    workers = workers or max(1, min(len(todo), cores))
    threads = threads or max(1, cores // workers)
    if workers * threads > cores:
        raise UsageError(f"--workers = {workers} x --threads-per-worker = {threads} = {workers * threads} threads: "
                         f"more than this machine's {cores} cores (runs sharing cores slow each other down)")
    biggest = sorted((j.estimate["memory_bytes"] for j in todo), reverse=True)[:workers]
    if sum(biggest) > physical_memory():
        raise UsageError(f"{workers} variants at once need about {sum(biggest) / 1e9:.1f} GB, more than this "
                         f"machine's {physical_memory() / 1e9:.1f} GB: give fewer --workers")
    return workers, threads


class Progress:
    """One line per variant event on stderr (running, progress with an ETA, finished, failed)."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.first: dict[str, tuple[float, float]] = {}

    def say(self, text: str) -> None:
        if not self.quiet:
            print(f"kolk sweep: {text}", file=sys.stderr, flush=True)

    def __call__(self, event) -> None:
        _, m = event
        name = m.get("variant")
        if m.get("state") == "running":
            self.say(f"{name}: running")
        elif m.get("state") == "progress":
            t0, w0 = self.first.setdefault(name, (m["t"], m["wall_s"]))
            rate = (m["wall_s"] - w0) / (m["t"] - t0) if m["t"] > t0 else math.nan
            eta = f", ETA {(m['end'] - m['t']) * rate / 60:.1f} min" if math.isfinite(rate) else ""
            self.say(f"{name}: t = {m['t']:.4g} of {m['end']:.4g} s{eta}")
        elif m.get("state") == "done":
            self.say(f"{name}: {m['status']} ({m['wall_s']:.1f} s)")


def _client(workers: int, threads: int, scheduler: str | None):
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        client = Client(scheduler)
        several = {w: n for w, n in client.nthreads().items() if n != 1}
        if several:
            client.close()
            raise UsageError(f"--scheduler {scheduler}: workers running {sorted(set(several.values()))} tasks at once "
                             "(start them with --nthreads 1: each variant takes its numba threads, "
                             "--threads-per-worker)")
        return client, None
    env = {"NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}  # before a worker imports numba
    saved = {k: os.environ.get(k) for k in env}
    signals = {s: signal.signal(s, signal.SIG_IGN) for s in SIGNALS}  # inherited by the workers: a Ctrl-C
    os.environ.update(env)  # reaches the whole process group, and the sweep, not the workers, decides how they stop
    try:  # the workers inherit the environment and the ignored signals; this process gets its own back
        with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # a crashed variant is not run again
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, memory_limit=0,
                                   dashboard_address=":0", silence_logs=logging.ERROR)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        for s, handler in signals.items():
            signal.signal(s, handler)
    return Client(cluster), cluster


def run_sweep(plan: Plan, out: Path, jobs: list[Job], *, workers: int | None = None, threads: int | None = None,
              scheduler: str | None = None, quiet: bool = False) -> dict:
    """Run the jobs' variants that are not finished; return the sweep's summary (sweep.json's)."""
    workers, threads = _workers(jobs, workers, threads, scheduler)
    for j in jobs:
        j.argv = [*j.argv, "--quiet", "--threads", str(threads)]
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        return _sweep(plan, out, jobs, workers, threads, scheduler, quiet)


@contextmanager
def _lock(out: Path):
    """One sweep at a time in a folder (an advisory lock on DIR/.sweep.lock)."""
    import fcntl

    with open(out / ".sweep.lock", "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise UsageError(f"{out}: another kolk sweep is running there") from None
        yield


def _sweep(plan, out, jobs, workers, threads, scheduler, quiet) -> dict:
    todo = [j for j in jobs if j.action != "skip"]
    progress = Progress(quiet)
    info = {"workers": workers, "threads_per_worker": threads, "scheduler": scheduler}
    t0 = time.perf_counter()
    for j in jobs:
        if j.action == "skip":
            progress.say(f"{j.variant.name}: finished before, skipped")
    _record(out, plan, jobs, info)
    if todo:
        _run_jobs(plan, out, todo, jobs, info, progress, workers, threads, scheduler)
    info["wall_s"] = time.perf_counter() - t0
    _record(out, plan, jobs, info)
    return json.loads((out / SWEEP_FILE).read_text())


def _run_jobs(plan, out, todo, jobs, info, progress, workers, threads, scheduler) -> None:
    from distributed import Event

    client, cluster = _client(workers, threads, scheduler)
    token = uuid.uuid4().hex
    stop_name, topic = f"kolk-sweep-stop-{token}", f"{TOPIC}-{token}"
    try:
        info["dashboard"] = client.dashboard_link
        info["workers"] = workers or len(client.scheduler_info()["workers"])
        progress.say(f"{len(todo)} variants on {info['workers']} workers x {threads} threads; "
                     f"Dask dashboard: {client.dashboard_link}")
        client.subscribe_topic(topic, progress)
        order = sorted(todo, key=lambda j: -j.estimate["particles"] * max(j.estimate["steps"], 1))
        futures = {client.submit(run_variant, j.variant.name, j.argv, stop_name, topic, key=f"kolk-{j.variant.name}-"
                                 f"{k}-{token[:8]}", pure=False, priority=len(order) - k): j
                   for k, j in enumerate(order)}
        for j in todo:
            j.status = "pending"
        with StopRequest() as stop:
            left = dict(futures)
            while left:
                for f in [f for f in left if f.done()]:
                    _finish(f, left.pop(f))
                    _record(out, plan, jobs, info)
                if stop() and not Event(stop_name, client=client).is_set():  # each run checkpoints and stops;
                    Event(stop_name, client=client).set()  # those not started return at once, pending
                    progress.say("stopping: running variants write a checkpoint; the rest stay pending")
                time.sleep(0.2)
            if stop():
                info["interrupted"] = stop.signum
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _finish(future, job: Job) -> None:
    try:
        result = future.result()
        job.status, job.wall_s = result["status"], result["wall_s"]
    except Exception as e:  # the worker died (a crash, or killed): the variant resumes next time
        job.status = (f"failed: the worker running it died ({type(e).__name__}); run the sweep again to resume it "
                      "from its latest checkpoint")
