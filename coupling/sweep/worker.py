"""What a Dask worker runs for one variant: the `kolk run` command line in process, its numba
threads set for the task's thread, progress sent to the client as Dask events, and a stop that
the client asks for through a Dask Event (the run then checkpoints and says interrupted)."""
from __future__ import annotations

import signal
import time

TOPIC = "kolk-sweep"  # the Dask event topic of the variants' progress
PROGRESS_EVERY_S = 10.0  # wall seconds between progress events of one variant
STOP_POLL_S = 1.0  # wall seconds between looks at the stop event


class SweepStop:
    """stop() of a run on a worker: True once the client set the sweep's stop event."""

    def __init__(self, event_name: str) -> None:
        from distributed import Event

        self.event = Event(event_name)
        self.signum: int | None = None
        self._next = 0.0

    def __call__(self) -> bool:
        now = time.monotonic()
        if self.signum is None and now >= self._next:
            self._next = now + STOP_POLL_S
            try:
                stopped = self.event.is_set()
            except Exception:  # the scheduler is gone: the sweep ended, this run checkpoints and stops
                stopped = True
            if stopped:
                self.signum = signal.SIGINT
        return self.signum is not None


def run_variant(name: str, argv: list[str], stop_event: str | None = None, topic: str = TOPIC) -> dict:
    """Run one variant; return {"status", "wall_s", "summary"} (summary: its run.json, or None).
    Every error ends as a status line, as `kolk run` would print it; a variant that starts after
    the sweep was asked to stop returns at once, "pending"."""
    from coupling.cli import error_line, parser
    from coupling.cli_run import execute, prepare
    from sph_core.interrupt import Interrupted

    def _emit(message: dict) -> None:
        try:
            from distributed import get_worker

            get_worker().log_event(topic, message)
        except ValueError:  # not on a worker (a test calling run_variant directly)
            pass

    t0 = time.perf_counter()
    stop = SweepStop(stop_event) if stop_event else None
    if stop is not None and stop():
        return {"status": "pending", "wall_s": None, "summary": None}
    args = parser().parse_args(argv)
    _emit({"variant": name, "state": "running"})
    last = [0.0]

    def progress(t: float, end: float) -> None:
        now = time.perf_counter()
        if now - last[0] >= PROGRESS_EVERY_S:
            last[0] = now
            _emit({"variant": name, "state": "progress", "t": t, "end": end, "wall_s": now - t0})

    try:
        summary = execute(prepare(args), args, stop, progress)
        status = summary["status"]
    except Interrupted as e:
        summary, status = None, str(e)
    except Exception as e:  # a failed variant is a status; the others go on
        summary, status = None, "failed: " + error_line(args, e)[0].removeprefix("error: ")
    result = {"status": status, "wall_s": time.perf_counter() - t0, "summary": summary}
    _emit({"variant": name, "state": "done", **{k: result[k] for k in ("status", "wall_s")}})
    return result
