"""A clean stop on SIGINT (Ctrl-C) or SIGTERM: the first signal asks the run to stop at its next
step boundary, where it writes a checkpoint, records the interruption and says how to resume;
a second signal acts at once (SIGINT: KeyboardInterrupt, SIGTERM: the process ends)."""
from __future__ import annotations

import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)
FIRED: int | None = None  # the signal a StopRequest of this process caught, if any


class Interrupted(Exception):
    """A run stopped by a signal at a step boundary, its checkpoint written; exit 128 + signal."""

    def __init__(self, signum: int | None, t: float, out, checkpoint: bool = True) -> None:
        signum = signum or signal.SIGINT
        self.signum, self.t, self.out, self.checkpoint = signum, t, out, checkpoint
        self.exit_code = 128 + signum
        super().__init__(f"interrupted at t = {t:.6g} s by {signal.Signals(signum).name}")


class StopRequest:
    """Callable: True once a stop signal arrived. As a context manager it installs the handlers
    (in the main thread only; elsewhere it never fires) and puts the previous ones back."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    def __call__(self) -> bool:
        return self.signum is not None

    def _handle(self, signum, frame) -> None:
        global FIRED
        self.signum = FIRED = signum
        signal.signal(signum, self._previous.get(signum) or signal.SIG_DFL)  # a second one acts at once

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                if signal.getsignal(s) is not signal.SIG_IGN:  # a signal ignored stays ignored
                    self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        self._previous.clear()


def failure_status(error: BaseException, t: float) -> str:
    """run.json's status of a run that `error` ended at time t."""
    if isinstance(error, Interrupted):
        return f"interrupted at t = {error.t:.6g} s"
    if isinstance(error, KeyboardInterrupt):
        return f"interrupted at t = {t:.6g} s, at once (a second signal): --resume goes on from the latest checkpoint"
    return f"failed: {type(error).__name__}: {error}"
