"""How kolk shares the cores with other programs: ThreadTuner.

A parallel region of numba's default `omp` layer waits for its slowest thread: beside one busy
process a 2,000-particle dam break ran 70x slower on 2 threads than on 1 (a thread that lost its
core stalls every region of the step). The `tbb` layer (pip's `tbb`, its library loaded by path)
holds up better under load but stays slower than 1 thread on small scenes and was 15-25 %
slower than `omp` on a quiet machine in 3 of 4 rounds; OMP_WAIT_POLICY=passive halves small
scenes on a quiet machine (measurements: docs/performance.md).

So the solver keeps numba's layer and tunes its thread count: it times its steps and now and
then a few at the next count down (or back up), keeping whichever ran faster. Where the kernel
says how many threads of other programs are ready to run (Linux: others_running), it starts on
and drops to the cores they leave, and probes up only into free cores. Results do not
depend on the thread count (every parallel loop writes its own entries; the reductions are
integer counts and minima), so switching changes only the speed. KOLK_TUNE_THREADS=0 keeps the
count fixed.
"""
from __future__ import annotations

import math
import os
import time
from collections import deque

TUNE_ENV = "KOLK_TUNE_THREADS"
WINDOW_S = 0.1  # seconds, and
MIN_STEPS = 3  # steps at the least, that a comparison of two counts takes from each
FIRST_WAIT_S = 0.5  # wall time at one count before the next probe of another
MAX_WAIT_S = 16.0  # the wait doubles after each probe that lost, up to this
GAP_STEPS = 50  # and is this many typical steps at the least (a probe costs about one step)
GAIN = 0.1  # a probe's typical step must be this much faster to switch
HOPELESS = 1.5  # a probe stops once its steps took this many times the current count's typical one
STALL = 3.0  # a step this many times the current count's typical one at the last decision, and
STALLED_STEPS = 2  # this many in a row: the load changed, probe now
POLL_S = 0.05  # seconds between readings of the run queue before a step (about 0.1 % of the time)
POLL_STAY_S = 0.2  # seconds from a drop in poll to the next probe up (it saw no stall)
SAMPLES = 3  # readings of the run queue whose least counts (busy_cores)


def _own_running() -> int:
    """This process's threads in state R (/proc/self/task)."""
    own = 0
    for tid in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{tid}/stat", "rb") as f:
            stat = f.read()
        own += stat[stat.rindex(b")") + 2] == ord("R")
    return own


def others_running() -> int | None:
    """Threads of other programs ready to run on this machine now: the kernel's count of
    runnable threads (/proc/loadavg, this reader included) less this process's own in state R
    (/proc/self/task, read before and after: a numba thread that stops spinning in between
    is not taken for another program); None where /proc does not say (not Linux), or where
    this process may use only some of the machine's cores (a container's cpuset: the count is
    the whole machine's). About 70 microseconds."""
    try:
        if cores() < (os.cpu_count() or 1):
            return None
        before = _own_running()
        with open("/proc/loadavg", "rb") as f:
            running = int(f.read().split()[3].split(b"/")[0])
        own = max(before, _own_running())
    except (OSError, ValueError, IndexError):
        return None
    return max(0, running - own)


def busy_cores(others=others_running) -> int | None:
    """Cores other programs hold: the least of SAMPLES readings of `others`, 1 ms apart, taken
    only while each says some are (a program, or a kernel thread, that ran for an instant does
    not count)."""
    least = None
    for k in range(SAMPLES):
        if k:
            time.sleep(1e-3)
        busy = others()
        if busy is None or busy == 0:
            return busy
        least = busy if least is None else min(least, busy)
    return least


def cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def layer_note() -> str:
    """Which threading layer runs (after a parallel loop has) and whether the tuner is on."""
    import numba

    tuned = "thread count tuned to the load" if tuning_on() else f"thread count fixed ({TUNE_ENV}=0)"
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel loop has run yet
        layer = "not chosen yet"
    return f"threading layer {layer}, {tuned}"


def tuning_on() -> bool:
    """KOLK_TUNE_THREADS: 1 (or unset) tunes, 0 keeps the count; anything else is refused."""
    from sph_core.schema import UsageError

    value = os.environ.get(TUNE_ENV, "1").strip()
    if value not in ("0", "1"):
        raise UsageError(f"environment variable {TUNE_ENV} = {value!r}: expected 0 (fixed thread count) or 1 (tuned)")
    return value == "1"


class Window:
    """Step times, their total kept as they come and go (no sum over the window a step)."""

    def __init__(self) -> None:
        self.times: deque[float] = deque()
        self.total = 0.0

    def add(self, seconds: float) -> None:
        self.times.append(seconds)
        self.total += seconds

    def trim(self) -> None:
        """Drop the oldest steps while the rest still make a full window."""
        while len(self.times) > MIN_STEPS and self.total - self.times[0] >= WINDOW_S:
            self.total -= self.times.popleft()

    def full(self) -> bool:
        return len(self.times) >= MIN_STEPS and self.total >= WINDOW_S

    def typical(self) -> float:
        """Mean step time without the slowest step: one step the system delayed does not decide,
        steps that stall often (a thread without its core) do."""
        return (self.total - max(self.times)) / (len(self.times) - 1)


class ThreadTuner:
    """The thread count of the next step, between 1 and `most`. It starts at `most`. After its
    first window (WINDOW_S seconds and MIN_STEPS steps at the least) and GAP_STEPS typical steps
    more, and then every `wait` seconds, it runs a window at the next count on the ladder (most,
    most/2, ..., 1), down or back up, and switches when its typical step took less than 1 - GAIN
    of the last window's at the current count. A probe stops as soon as its steps take HOPELESS
    times the typical one, after two steps, or after one that took twice that (a count that
    stalls, or fewer threads on a quiet machine, costs a step or two). Each probe that lost
    doubles the wait, to MAX_WAIT_S, a switch resets it: a load that comes or goes is followed
    within seconds, and quiet runs probe rarely. The wait is GAP_STEPS typical steps at the
    least, so probes cost about 2 % of a run whose steps take seconds. A load that arrives
    between probes is met at once: after STALLED_STEPS steps in a row that took STALL times the
    typical step of the last decision, those steps are the current count's window and a probe
    starts (before, a run that met the load after a probe stayed on stalled threads until the
    next one). Where `others` (others_running) counts the threads of other programs ready to
    run, the tuner starts on the cores they leave, drops to them at the first stalled step or
    before a step every POLL_S (poll; no probe: a stalled step of a small scene costs 30-60
    steps of one thread) and skips a probe up that would need a core they hold, checking again
    every FIRST_WAIT_S."""

    def __init__(self, most: int, clock=time.perf_counter, others=others_running, n_cores: int | None = None) -> None:
        self.ladder = sorted({max(1, most >> k) for k in range(most.bit_length())}, reverse=True)
        self.level = 0
        self.clock = clock
        self.wait = FIRST_WAIT_S
        self.next_probe = clock()
        self.recent = Window()  # step times at the current count, the latest window
        self.probe: tuple[int, Window, float] | None = None  # (level, its steps, current typical) while probing
        self.probes = 0
        self.steps_at: dict[int, int] = {}  # thread count -> steps run at it
        self.reference = 0.0  # the current count's typical step at the last decision (0: none yet)
        self.stalled = Window()  # the steps in a row since that took STALL times the reference
        self.fastest = math.inf  # the fastest step at the current count: the reference until there is one
        self.next_poll = clock() + POLL_S
        self.others = others
        self.cores = cores() if n_cores is None else n_cores
        if len(self.ladder) > 1:
            busy = busy_cores(others)
            if busy is not None:
                self.level = self._fitting(busy)
        self.first = self.level == 0  # on every thread, no window yet and no switch

    def _fitting(self, busy: int) -> int:
        """The ladder's level of the most threads that fit the cores `busy` threads leave."""
        free = max(1, self.cores - busy)
        return next((k for k, n in enumerate(self.ladder) if n <= free), len(self.ladder) - 1)

    def _busy_level(self) -> int | None:
        """The level that fits the cores other programs leave now, or None where unknown."""
        busy = busy_cores(self.others)
        return None if busy is None else self._fitting(busy)

    @property
    def threads(self) -> int:
        """The count the next step runs at."""
        return self.ladder[self.probe[0] if self.probe else self.level]

    def poll(self) -> None:
        """Before a step: every POLL_S, down to the cores other programs leave if they hold one
        of ours (a load that came while the caller paused costs no stalled step). A blip of the
        run queue costs POLL_STAY_S on fewer threads: the probe up then wins."""
        now = self.clock()
        if self.probe is None and now >= self.next_poll:
            self.next_poll = now + POLL_S
            self._leave_busy_cores(stay=POLL_STAY_S)

    def record(self, seconds: float) -> None:
        """After a step that took `seconds` at `threads`."""
        n = self.threads
        self.steps_at[n] = self.steps_at.get(n, 0) + 1
        if self.probe is None:
            self.recent.add(seconds)
            self.recent.trim()
            if len(self.ladder) == 1:
                return
            if not self.reference and self.recent.full():
                self.reference = self.recent.typical()
                # the first probe too waits GAP_STEPS steps (a 30-step bench lost 2 to one thread)
                if self.first:
                    self.first = False
                    self.next_probe = max(self.next_probe, self.clock() + GAP_STEPS * self.reference)
            usual, self.fastest = self.reference or self.fastest, min(self.fastest, seconds)
            if seconds > STALL * usual and not self.stalled.times and self._leave_busy_cores():
                return
            if self.reference and seconds > STALL * self.reference:
                self.stalled.add(seconds)
                if len(self.stalled.times) >= STALLED_STEPS:  # the load changed: probe now
                    self.recent, self.stalled, self.wait = self.stalled, Window(), FIRST_WAIT_S
                    self._start_probe()
                    return
            elif self.stalled.times:
                self.stalled = Window()
            if self.recent.full() and self.clock() >= self.next_probe:
                self._start_probe()
            return
        level, times, usual = self.probe
        times.add(seconds)
        n = len(times.times)
        hopeless = times.total >= HOPELESS * n * usual and (n >= 2 or seconds >= 2 * HOPELESS * usual)
        if not (hopeless or times.full()):
            return
        self.probe = None
        if not hopeless and times.typical() < (1.0 - GAIN) * usual:
            self._switch(level, times)  # soon back, if noise won
        else:
            self.wait = min(2.0 * self.wait, MAX_WAIT_S)
            self.reference = usual
        self.next_probe = self.clock() + max(self.wait, GAP_STEPS * self.reference)

    def _leave_busy_cores(self, stay: float = FIRST_WAIT_S) -> bool:
        """Down to the cores other programs leave, if they hold one of ours (at a stalled step
        and in poll), for `stay` seconds before the next probe up; whether it switched."""
        fits = self._busy_level() if self.level < len(self.ladder) - 1 else None
        if fits is None or fits <= self.level:
            return False
        self._switch(fits, Window())
        self.next_probe = self.clock() + stay
        return True

    def _switch(self, level: int, window: Window) -> None:
        """Run at `level` from now on, `window` its steps so far (the probe's, or none)."""
        self.level, self.recent, self.stalled, self.wait = level, window, Window(), FIRST_WAIT_S
        self.first = False
        self.fastest = min(window.times, default=math.inf)
        self.reference = window.typical() if window.full() else 0.0

    def _start_probe(self) -> None:
        candidate = self._candidate()
        if candidate < self.level:  # up the ladder: only into cores no other program holds
            fits = self._busy_level()
            if fits is not None and fits > candidate:
                self.next_probe = self.clock() + max(FIRST_WAIT_S, GAP_STEPS * self.reference)
                return
        self.probe = (candidate, Window(), self.recent.typical())
        self.probes += 1

    def _candidate(self) -> int:
        """The level a probe tries: one down the ladder, or back up from the bottom; from the
        middle of a longer ladder, down and up in turn."""
        if self.level == 0:
            return 1
        if self.level == len(self.ladder) - 1:
            return self.level - 1
        return self.level + (1 if self.probes % 2 else -1)
