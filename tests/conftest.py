"""Ends the test process with os._exit once pytest has reported its result.

Twice (CI of 2026-12-20 and a fresh clone here) the process aborted in glibc's free()
("corrupted double-linked list") during interpreter shutdown, after every test had passed and
pytest had printed its summary; the exit code (134) then failed `make test`. It was not
reproduced in 50 short processes that step the solver (with and without dask imported), in 10
runs of the FMU tests, in runs of the sweep tests, nor under glibc's malloc checks; the cause
is open (docs/known-problems.md). Nothing is written at shutdown that a test reads.
"""
import os
import sys

import pytest


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    status = getattr(config, "_kolk_exit_status", None)
    if status is not None:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(int(status))


def pytest_sessionfinish(session, exitstatus):
    session.config._kolk_exit_status = exitstatus
