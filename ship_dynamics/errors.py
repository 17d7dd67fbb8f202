"""Errors of the FMI layer (checking, describing and stepping FMUs)."""
from __future__ import annotations


class FmuError(RuntimeError):
    """An FMU cannot be used or failed; the message names the FMU file."""


class FmuCheckError(FmuError):
    """The FMU does not fit its component: not an FMU, no co-simulation, a variable missing or wrong."""


class FmuStepError(FmuError):
    """doStep returned Discard, Error or Fatal; the message gives the status and the time."""

    def __init__(self, message: str, status: int, time: float) -> None:
        super().__init__(message)
        self.status = status  # FMI status code returned by doStep
        self.time = time  # communication point the step started from [s]
