"""The thread tuner (sph_core.threads): on a model machine whose step time depends on the
thread count and the load, it runs at the faster count, follows a load that comes and goes,
and its probes cost little; and switching the count mid-run leaves the run's results as they were."""
import subprocess
import sys
import time

import numba
import numpy as np
import pytest

from sph_core.threads import FIRST_WAIT_S, GAP_STEPS, MAX_WAIT_S, STALLED_STEPS, ThreadTuner

QUIET = {2: 1.0e-3, 1: 1.6e-3}  # seconds a step, by thread count
LOADED = {2: 40e-3, 1: 1.7e-3}  # a thread without its core stalls every parallel region


class Machine:
    """Two cores; `others` (the run queue's other threads) says 1 while loaded, or None (a
    system without /proc) when blind."""

    def __init__(self, blind=False):
        self.now = 0.0
        self.loaded = False
        self.blind = blind

    def clock(self):
        return self.now

    def others(self):
        return None if self.blind else int(self.loaded)

    def tuner(self):
        return ThreadTuner(2, clock=self.clock, others=self.others, n_cores=2)

    def run(self, tuner, seconds, times):
        """Steps for `seconds` of wall time; returns the steps taken at each count."""
        self.loaded = times is LOADED
        end, taken = self.now + seconds, {1: 0, 2: 0}
        while self.now < end:
            tuner.poll()
            n = tuner.threads
            self.now += times[n]
            tuner.record(times[n])
            taken[n] += 1
        return taken


@pytest.mark.parametrize("blind", [True, False], ids=["blind", "run_queue"])
def test_the_tuner_keeps_the_faster_count_and_follows_the_load(blind):
    m = Machine(blind)
    tuner = m.tuner()
    quiet = m.run(tuner, 30.0, QUIET)
    assert quiet[1] < 0.01 * quiet[2]  # a few probes at 1 thread
    assert tuner.wait == MAX_WAIT_S  # each lost: probes now 16 s apart
    t0 = m.now
    loaded = m.run(tuner, 60.0, LOADED)
    assert tuner.threads == 1 and loaded[2] < (60 if blind else 2)  # blind, probes at 2 stop after 2 steps
    ideal = 60.0 / LOADED[1]
    assert loaded[1] + loaded[2] > (0.95 if blind else 0.99) * ideal  # of staying on 1 thread throughout
    assert m.now - t0 >= 60.0
    back = m.run(tuner, (MAX_WAIT_S if blind else FIRST_WAIT_S) + 1.0, QUIET)
    assert tuner.threads == 2 and back[2] > back[1]  # the load has gone: back on 2


@pytest.mark.parametrize("blind", [True, False], ids=["blind", "run_queue"])
def test_a_load_that_arrives_between_probes_is_met_within_a_few_steps(blind):
    """A short run (a bench after its warm-up) that meets the load after its probes had found
    2 threads faster: it goes to 1 thread after STALLED_STEPS stalled steps (blind) or after
    the first (the run queue shows the other program), not at the next probe, seconds later."""
    m = Machine(blind)
    tuner = m.tuner()
    m.run(tuner, 4.0, QUIET)
    assert tuner.threads == 2 and tuner.next_probe - m.now > 1.0  # the next probe is over a second away
    loaded = m.run(tuner, 0.5, LOADED)
    assert tuner.threads == 1 and loaded[2] == (STALLED_STEPS if blind else 1)
    share = loaded[1] / (0.5 / LOADED[1])  # of staying on 1 thread: 0.84 blind, the stalled steps cost 0.08 s
    assert share > (0.8 if blind else 0.9)


def test_a_load_that_came_while_the_run_paused_costs_no_stalled_step():
    """The caller paused (a coupled run's other components, a bench starting its load): the
    run queue is read before the next step."""
    m = Machine()
    tuner = m.tuner()
    m.run(tuner, 4.0, QUIET)
    m.now += 0.2
    loaded = m.run(tuner, 0.5, LOADED)
    assert tuner.threads == 1 and loaded[2] == 0


def test_a_run_that_starts_beside_a_load_starts_on_the_cores_it_leaves():
    m = Machine()
    m.loaded = True
    tuner = m.tuner()
    assert tuner.threads == 1
    loaded = m.run(tuner, 5.0, LOADED)
    assert loaded[2] == 0  # probes up are skipped while the other program holds its core
    assert ThreadTuner(16, clock=m.clock, others=lambda: 1, n_cores=16).threads == 8  # the ladder's rung that fits 15
    assert ThreadTuner(2, clock=m.clock, others=lambda: None, n_cores=2).threads == 2  # blind: all of them


@pytest.mark.parametrize("blind", [True, False], ids=["blind", "run_queue"])
def test_lone_slow_steps_on_a_quiet_machine_start_no_probe(blind):
    m = Machine(blind)
    tuner = m.tuner()
    m.run(tuner, 4.0, QUIET)  # the next periodic probe 3 s away
    probes = tuner.probes
    for _ in range(50):  # every 20th step delayed 5x (the system's hiccups)
        m.run(tuner, 19 * QUIET[2], QUIET)
        m.run(tuner, 1e-9, {2: 5 * QUIET[2], 1: 5 * QUIET[1]})
    assert tuner.probes == probes and tuner.threads == 2


@pytest.mark.parametrize("blind", [True, False], ids=["blind", "run_queue"])
def test_steps_of_seconds_are_probed_every_gap_steps_at_most(blind):
    """A million-particle step takes seconds: probes every 0.5-16 s would put a third of the
    steps on the slower count (10 of 32 in a 3D bench at 1M particles), and a first probe
    right after the first window 2 of them."""
    m = Machine(blind)
    slow = {2: 1.8, 1: 3.0}
    bench = m.run(m.tuner(), 32 * slow[2], slow)
    assert bench[1] == 0 and bench[2] >= 32
    taken = m.run(m.tuner(), 400 * slow[2], slow)
    assert taken[1] <= 2 * (sum(taken.values()) // GAP_STEPS)  # a probe of 2 steps every GAP_STEPS at most
    assert 0 < taken[1] < 0.05 * taken[2]


def test_a_blip_of_the_run_queue_at_the_first_step_costs_no_more_than_a_later_one():
    """The first probe waits GAP_STEPS steps, but not after a drop to fewer threads: the run
    is back on both threads after POLL_STAY_S and a window."""
    m = Machine()
    tuner = m.tuner()
    quiet = {2: 0.02, 1: 0.032}  # steps of a larger scene
    m.run(tuner, 0.03, quiet)  # the first window not full yet
    tuner.next_poll = m.now
    m.loaded = True  # the other program is seen at this poll only
    tuner.poll()
    assert tuner.threads == 1 and not tuner.reference
    back = m.run(tuner, 1.0, quiet)
    assert tuner.threads == 2 and back[1] < 0.3 * (back[1] + back[2])


@pytest.mark.parametrize("blind", [True, False], ids=["blind", "run_queue"])
def test_a_switch_that_noise_won_is_taken_back_within_a_second(blind):
    m = Machine(blind)
    tuner = m.tuner()
    m.run(tuner, 2.0, QUIET)
    tuner.level = 1  # as if one noisy window had sent it to 1 thread
    tuner.wait = FIRST_WAIT_S
    tuner.next_probe = m.now + FIRST_WAIT_S
    m.run(tuner, FIRST_WAIT_S + 0.2, QUIET)
    assert tuner.threads == 2


def test_one_thread_or_a_longer_ladder():
    assert ThreadTuner(1).ladder == [1] and ThreadTuner(16).ladder == [16, 8, 4, 2, 1]
    m = Machine()
    alone = ThreadTuner(1, clock=m.clock)
    m.run(alone, 5.0, {1: 1e-3})
    assert alone.threads == 1 and alone.probes == 0


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_switching_the_thread_count_every_step_leaves_the_run_bit_for_bit_as_it_was(monkeypatch):
    """The dam break with water and walls for 60 steps, on 2 threads throughout and on 1 and 2
    in turn: every parallel loop writes its own entries, so the results are the same bits."""
    from sph_core.cases import dambreak_dict
    from sph_core.scene import scene_from_dict
    from sph_core.solver import Solver

    class Alternate:
        def __init__(self):
            self.k = 0

        @property
        def threads(self):
            return 1 + self.k % 2

        def poll(self):
            pass

        def record(self, seconds):
            self.k += 1

    runs = []
    for tuner in (None, Alternate()):
        numba.set_num_threads(2)
        s = Solver(scene_from_dict(dambreak_dict(0.01, {"gravity": {}, "viscosity": {}, "xsph": {}})))
        s.tuner = tuner
        for _ in range(60):
            s.step()
        runs.append((s.particles.pos.copy(), s.particles.vel.copy(), s.particles.rho.copy()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b in zip(*runs):
        assert np.array_equal(a, b)
    assert not np.array_equal(runs[0][0], Solver(scene_from_dict(dambreak_dict(
        0.01, {"gravity": {}, "viscosity": {}, "xsph": {}}))).particles.pos)  # they did move


def test_a_bad_kolk_tune_threads_is_one_line(monkeypatch):
    from sph_core.schema import UsageError
    from sph_core.threads import tuning_on

    monkeypatch.setenv("KOLK_TUNE_THREADS", "off")
    with pytest.raises(UsageError, match="KOLK_TUNE_THREADS = 'off': expected 0"):
        tuning_on()
    monkeypatch.setenv("KOLK_TUNE_THREADS", "0")
    assert tuning_on() is False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_run_queue_counts_a_busy_program_and_not_this_ones_threads():
    from sph_core.threads import others_running

    if others_running() is None:
        pytest.skip("this process may use only some of the cores: the tuner is blind here")
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.3)
        assert min(others_running() for _ in range(5)) >= 1  # runnable while it waits for a core, too
    finally:
        busy.kill()
        busy.wait()
    assert isinstance(others_running(), int)


def test_a_process_on_some_of_the_cores_does_not_read_the_whole_machines_run_queue(monkeypatch):
    import sph_core.threads as threads

    monkeypatch.setattr(threads, "cores", lambda: 1)
    monkeypatch.setattr(threads.os, "cpu_count", lambda: 64)
    assert threads.others_running() is None  # blind: the tuner times its steps as before
