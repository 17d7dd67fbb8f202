"""Thin layer over the FMI 2.0 and 3.0 co-simulation calls, through FMPy: one interface for both.

Every call that returns a status above Warning raises FmiCallError; the FMU's recent log
messages are kept in FmiSlave.log for error reports. After a Fatal status no FMI function is called
again, not even freeInstance (FMI 2.0 sec. 2.1.3): the instance is abandoned. This also keeps
pythonfmu FMUs, which release their Python objects twice when freed after an exception, from
crashing the interpreter.

A PythonFMU binary (pythonfmu 0.7, pythonfmu3) stays loaded until the process exits (its symbols
are GNU-unique, so dlclose keeps it). At exit the C++ runtime deletes its static interpreter
state, then the library's destructor resets that state and so writes into the freed block, which
now and then aborts the process ("corrupted double-linked list"). So FmiSlave resets the state
itself, through the binary's own finalizePythonInterpreter: when it frees the instance, when its
instantiation fails and, for an instance never freed, at interpreter exit (before the C exit).
"""
from __future__ import annotations

import atexit
from collections import deque
from ctypes import byref
from typing import Any, Callable, Sequence

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import ModelDescription

STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
FATAL = 4  # FMI status code after which no function may be called on the instance
LOG_LENGTH = 20  # log messages kept per instance
PYTHONFMU_TOOL = "PythonFMU"  # generationTool of the FMUs (PythonFMU, PythonFMU3) whose state is reset
PYTHONFMU_RESET = "finalizePythonInterpreter"  # a PythonFMU binary's reset of its static state
_unreset: dict[int, Callable[[], None]] = {}  # id -> reset of the PythonFMU binaries loaded, not reset


@atexit.register
def _reset_at_exit() -> None:
    """Reset the PythonFMU binaries whose instance was never freed (module docstring)."""
    while _unreset:
        _unreset.popitem()[1]()


def status_name(status: int) -> str:
    """FMI status code -> name (the codes are the same in FMI 2.0 and 3.0)."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"illegal status {status}"


class FmiCallError(Exception):
    """An FMI function returned Discard, Error or Fatal (or the FMU could not be instantiated)."""

    def __init__(self, function: str, status: int, log: Sequence[str] = ()) -> None:
        super().__init__(f"{function} returned {status_name(status)}" + log_suffix(log))
        self.function = function
        self.status = status
        self.log = list(log)  # the FMU's last log messages when the call failed


def log_suffix(log: Sequence[str]) -> str:
    """'; FMU log: a | b' for error messages, or '' when the FMU said nothing."""
    return "; FMU log: " + " | ".join(log) if log else ""


class FmiSlave:
    """One co-simulation instance of an extracted FMU (FMI 2.0 or 3.0)."""

    def __init__(self, unzip_dir: str, model_description: ModelDescription, instance_name: str) -> None:
        self.version = 3 if model_description.fmiVersion.startswith("3") else 2
        slave_class = FMU3Slave if self.version == 3 else FMU2Slave
        self.log: deque[str] = deque(maxlen=LOG_LENGTH)
        self._fmu = slave_class(
            guid=model_description.guid,
            unzipDirectory=unzip_dir,
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self._alive = False  # True from instantiate until free or a Fatal status
        self._reset_id = None  # the key of this binary's reset in _unreset (module docstring)
        if (model_description.generationTool or "").startswith(PYTHONFMU_TOOL):
            reset = getattr(self._fmu.dll, PYTHONFMU_RESET, None)
            if reset is not None:
                reset.argtypes, reset.restype = [], None
                self._reset_id = id(reset)
                _unreset[self._reset_id] = reset  # held there, so the id stays its own

    def _call(self, function: str, *args: Any) -> Any:
        if not self._alive:
            raise FmiCallError(function, FATAL, ["the instance is freed, or abandoned after a Fatal status"])
        try:
            return getattr(self._fmu, function)(*args)
        except FMICallException as e:
            if e.status >= FATAL:
                self._alive = False
            raise FmiCallError(e.function, e.status, list(self.log)) from None

    # log callbacks (FMPy formats FMI 2.0's variadic messages before they get here)
    def _log2(self, env, instance, status, category, message) -> None:
        self._log3(env, status, category, message)

    def _log3(self, env, status, category, message) -> None:
        text = " ".join(message.decode("utf-8", "replace").split())
        self.log.append(f"[{status_name(status)}] {text}")

    def instantiate(self) -> None:
        try:
            if self.version == 3:
                self._fmu.instantiate(loggingOn=True, logMessage=self._log3)
            else:
                from fmpy import calloc, free
                from fmpy.logging import addLoggerProxy

                callbacks = fmi2CallbackFunctions()
                callbacks.logger = fmi2CallbackLoggerTYPE(self._log2)
                callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
                callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
                addLoggerProxy(byref(callbacks))
                self._callbacks = callbacks  # keep the C callbacks alive as long as the instance
                self._fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception:  # FMPy raises a plain Exception when instantiation returns NULL
            self._reset_state()
            raise FmiCallError("instantiate", FATAL, list(self.log)) from None
        self._alive = True

    def enter_initialization(self, start_time: float) -> None:
        if self.version == 3:
            self._call("enterInitializationMode", None, start_time)
        else:
            self._call("setupExperiment", None, start_time)
            self._call("enterInitializationMode")

    def exit_initialization(self) -> None:
        self._call("exitInitializationMode")

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._call("getFloat64" if self.version == 3 else "getReal", list(vrs))

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        self._call("setFloat64" if self.version == 3 else "setReal", list(vrs), [float(v) for v in values])

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        self._call("setInt32" if self.version == 3 else "setInteger", list(vrs), [int(v) for v in values])

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        self._call("setBoolean", list(vrs), [bool(v) for v in values])

    def do_step(self, t: float, dt: float) -> bool:
        """fmi2DoStep / fmi3DoStep from t over dt [s]; True when the FMU asks to terminate (FMI 3.0)."""
        if self.version == 3:
            _event, terminate, _early, _last = self._call("doStep", t, dt)
            return bool(terminate)
        self._call("doStep", t, dt)
        return False

    def get_state(self) -> Any:
        return self._call("getFMUState" if self.version == 3 else "getFMUstate")

    def set_state(self, state: Any) -> None:
        self._call("setFMUState" if self.version == 3 else "setFMUstate", state)

    def serialize_state(self, state: Any) -> bytes:
        return self._call("serializeFMUState" if self.version == 3 else "serializeFMUstate", state)

    def deserialize_state(self, data: bytes) -> Any:
        return self._call("deserializeFMUState" if self.version == 3 else "deSerializeFMUstate", data)

    def free_state(self, state: Any) -> None:
        if self._alive:
            self._call("freeFMUState" if self.version == 3 else "freeFMUstate", state)

    def terminate(self) -> None:
        if self._alive:
            self._call("terminate")

    def _reset_state(self) -> None:
        """Reset a PythonFMU binary's static state once, while its library is surely loaded."""
        reset = _unreset.pop(self._reset_id, None)
        if reset is not None:
            reset()

    def free(self) -> None:
        """Free the instance and unload the library, unless it was abandoned after a Fatal status.
        A PythonFMU binary's static state is reset first, while the library is surely loaded."""
        self._reset_state()
        if self._alive:
            self._alive = False
            self._fmu.freeInstance()
