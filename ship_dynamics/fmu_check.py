"""Checks an FMU's modelDescription before a run, so a misfit fails early with a clear message.

check_fmu verifies that the file exists and is an undamaged FMU (a zip whose members pass their CRC
checks, with a modelDescription.xml whose root is fmiModelDescription), that it is
FMI 2.0 or 3.0 and supports co-simulation, that each expected variable exists with the right
causality and type, that declared units agree, and that it has a binary for this platform.
"""
from __future__ import annotations

import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable
from xml.etree import ElementTree

import fmpy
from fmpy.model_description import ModelDescription, read_model_description

from ship_dynamics.errors import FmuCheckError
from ship_dynamics.units import BASE_UNITS

REAL_TYPES = {"Real", "Float64"}  # FMI 2.0 and FMI 3.0 names of a 64-bit real
_BASE_NAMES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class ExpectedVariable:
    """A variable a component needs: its FMU name, what it serves, causality, types, and unit."""

    variable: str  # name in the FMU
    role: str  # what needs it, for messages, e.g. "port 'velocity'"
    causalities: tuple[str, ...]  # accepted causalities
    types: tuple[str, ...] = ()  # accepted FMI types; empty accepts any
    unit: str | None = None  # unit the component works in; None: not checked


def open_model_description(path: str | Path) -> ModelDescription:
    """Read the modelDescription of an FMU file, raising FmuCheckError if it is missing, damaged or no FMU."""
    path = Path(path)
    if not path.is_file():
        raise FmuCheckError(f"FMU file {path}: " + ("is not a file" if path.exists() else "does not exist"))
    _check_root(path, _read_archive(path))
    try:
        return read_model_description(str(path), validate=True)
    except Exception as e:  # FMPy raises ValidationError, lxml errors, or plain exceptions
        raise FmuCheckError(f"FMU file {path}: modelDescription.xml is not valid: {_one_line(e)}") from None


def _one_line(error: Exception, most: int = 3) -> str:
    """The message of error on one line: its first `most` lines joined, and how many there were."""
    lines = [line.strip(" -") for line in str(error).splitlines() if line.strip(" -")]
    more = f" ({len(lines)} lines in all)" if len(lines) > most else ""
    return "; ".join(lines[:most]).replace(":; ", ": ") + more


def _read_archive(path: Path) -> bytes:
    """modelDescription.xml of the FMU at path, once every member of the archive passes its CRC check."""
    if not zipfile.is_zipfile(path):
        raise FmuCheckError(f"FMU file {path}: is not an FMU (not a zip archive)")
    try:
        with zipfile.ZipFile(path) as archive:
            if "modelDescription.xml" not in archive.namelist():
                raise FmuCheckError(f"FMU file {path}: is not an FMU (the zip archive has no modelDescription.xml)")
            for info in archive.infolist():
                _read_member(path, archive, info)
            return archive.read("modelDescription.xml")
    except FmuCheckError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, RuntimeError, NotImplementedError) as e:
        raise FmuCheckError(f"FMU file {path}: is damaged (its zip archive cannot be read: {_one_line(e)})") from None


def _read_member(path: Path, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> None:
    """Read one member through, so that its CRC is checked."""
    try:
        with archive.open(info) as member:
            while member.read(1 << 20):
                pass
    except (zipfile.BadZipFile, zlib.error, EOFError) as e:
        raise FmuCheckError(f"FMU file {path}: is damaged: its member {info.filename} cannot be read "
                            f"({_one_line(e)})") from None


def _check_root(path: Path, xml: bytes) -> None:
    """modelDescription.xml is XML whose root is an fmiModelDescription with fmiVersion and modelName."""
    try:
        root = ElementTree.fromstring(xml)
    except ElementTree.ParseError as e:
        raise FmuCheckError(f"FMU file {path}: modelDescription.xml is not XML: {e}") from None
    tag = root.tag.rsplit("}", 1)[-1]
    if tag != "fmiModelDescription":
        raise FmuCheckError(f"FMU file {path}: modelDescription.xml is not an FMI model description "
                            f"(its root element is <{tag}>, expected <fmiModelDescription>)")
    missing = [name for name in ("fmiVersion", "modelName") if name not in root.attrib]
    if missing:
        raise FmuCheckError(f"FMU file {path}: modelDescription.xml: <fmiModelDescription> lacks the "
                            f"attribute(s) {', '.join(missing)}")


def declared_unit(variable) -> str | None:
    """The unit a model variable declares, directly or through its declared type."""
    if variable.unit is not None:
        return variable.unit
    return variable.declaredType.unit if variable.declaredType is not None else None


def same_unit(model_description: ModelDescription, fmu_unit: str, unit: str) -> bool:
    """True if fmu_unit is unit by name, or by its UnitDefinitions entry (same SI exponents, factor 1, offset 0)."""
    if fmu_unit == unit:
        return True
    definition = next((u for u in model_description.unitDefinitions if u.name == fmu_unit), None)
    if definition is None or definition.baseUnit is None or unit not in BASE_UNITS:
        return False
    base = definition.baseUnit
    exponents = {name: getattr(base, name) for name in _BASE_NAMES if getattr(base, name)}
    return exponents == BASE_UNITS[unit] and base.factor == 1.0 and base.offset == 0.0


def platform_binary(model_description: ModelDescription) -> str:
    """Path inside the FMU of the co-simulation binary for this platform."""
    folder = fmpy.platform_tuple if model_description.fmiVersion.startswith("3") else fmpy.platform
    return f"binaries/{folder}/{model_description.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"


def check_fmu(path: str | Path, expected: Iterable[ExpectedVariable]) -> ModelDescription:
    """Check the FMU at path against the expected variables; return its model description."""
    path = Path(path)
    md = open_model_description(path)
    if md.fmiVersion not in ("2.0",) and not md.fmiVersion.startswith("3."):
        raise FmuCheckError(f"FMU file {path}: FMI version {md.fmiVersion} is not supported (2.0 or 3.0 only)")
    if md.coSimulation is None:
        kinds = "model exchange" if md.modelExchange is not None else "no interface type"
        raise FmuCheckError(f"FMU file {path}: does not support co-simulation (it declares {kinds} only)")

    variables = {v.name: v for v in md.modelVariables}
    for want in expected:
        var = variables.get(want.variable)
        if var is None:
            raise FmuCheckError(
                f"FMU file {path}: has no variable {want.variable!r} (needed for {want.role}); "
                f"its variables are {sorted(variables)}"
            )
        if var.causality not in want.causalities:
            raise FmuCheckError(
                f"FMU file {path}: variable {want.variable!r} (for {want.role}) has causality "
                f"{var.causality!r}, expected {' or '.join(map(repr, want.causalities))}"
            )
        if want.types and var.type not in want.types:
            raise FmuCheckError(
                f"FMU file {path}: variable {want.variable!r} (for {want.role}) is of type {var.type}, "
                f"expected {' or '.join(want.types)}"
            )
        unit = declared_unit(var)
        if want.unit is not None and unit is not None and not same_unit(md, unit, want.unit):
            raise FmuCheckError(
                f"FMU file {path}: variable {want.variable!r} (for {want.role}) has unit {unit!r}, "
                f"expected {want.unit!r}"
            )

    binary = platform_binary(md)
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    if binary not in names:
        present = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        raise FmuCheckError(
            f"FMU file {path}: has no binary for this platform (expected {binary}; "
            f"binaries present: {', '.join(present) or 'none'})"
        )
    return md
