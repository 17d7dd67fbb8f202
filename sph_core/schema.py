"""Typed reading of scene tables: every failure names the file, the key and the value."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

REQUIRED = object()  # a key without a default


def is_numbers(v: Any, size: int | None = None) -> bool:
    """A list of finite numbers (no bools), of the given size if any."""
    return (isinstance(v, list) and (size is None or len(v) == size)
            and all(not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) for x in v))


class SceneError(ValueError):
    """A scene that cannot run; the message is one line naming file, key and value."""


class UsageError(SceneError):
    """A command-line option that cannot apply to the scene or the command (exit status 2)."""


BINARY_PROBE = 4096  # leading bytes searched for a NUL byte: a binary file, not a scene
INTEGER_MAX = 1_000_000  # largest integer a scene key takes unless the key sets its own bound


def read_toml(path: str | Path) -> dict:
    """The parsed TOML file; a missing, unreadable or binary file, text that is not UTF-8 or
    bad TOML is a SceneError naming it."""
    path = Path(path)
    if path.is_dir():
        raise SceneError(f"{path}: scene file not found: it is a folder")
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise SceneError(f"{path}: cannot read the scene file: {e.strerror or e}") from None
    return parse_toml(raw, str(path))


def parse_toml(raw: bytes, source: str) -> dict:
    """The TOML document in raw bytes, errors naming `source`."""
    text = toml_text(raw, source)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{source}: not valid TOML: {e}") from None
    except RecursionError:
        raise SceneError(f"{source}: not valid TOML: arrays or tables nested too deeply") from None


def toml_text(raw: bytes, source: str) -> str:
    """raw decoded as UTF-8, the encoding TOML prescribes; binary or other text is a SceneError."""
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise SceneError(f"{source}: UTF-16 text, not a TOML scene: save it as UTF-8")
    nul = raw.find(b"\0", 0, BINARY_PROBE)
    if nul >= 0:
        raise SceneError(f"{source}: a binary file, not a TOML scene (NUL byte at offset {nul})")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        raise SceneError(f"{source}: not UTF-8 text: byte 0x{raw[e.start]:02x} at offset {e.start} "
                         f"(line {line}): a TOML scene is UTF-8") from None


def number_text(x: float) -> str:
    """A bound as a message gives it: integers as they are, floats in %g form (1e+06, 0.001)."""
    return str(x) if isinstance(x, int) else f"{x:g}"


def bound_text(op: str, bound: float, unit: str = "", why: str = "") -> str:
    """"must be <= 30000 kg/m^3 (why)": the message of a value beyond a bound."""
    unit = f" {unit}" if unit and unit != "1" else ""
    return f"must be {op} {number_text(bound)}{unit}" + (f" ({why})" if why else "")


class Table:
    """A TOML table being read, with its dotted path for messages."""

    def __init__(self, data: dict, source: str, path: str = ""):
        if not isinstance(data, dict):
            raise SceneError(f"{source}: {path or 'scene'} = {data!r}: expected a table")
        self.data = data
        self.source = source
        self.path = path
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def fail(self, name: str, value: Any, why: str) -> SceneError:
        return SceneError(f"{self.source}: {self.key(name)} = {value!r}: {why}")

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = REQUIRED) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is REQUIRED:
                raise SceneError(f"{self.source}: {self.key(name)}: required key is missing")
            return default
        return self.data[name]

    def number(self, name: str, default: Any = REQUIRED, *, positive=False, min=None, max=None,
               unit: str = "", why: str = "") -> float:
        """A finite number; positive: > 0; min, max: inclusive bounds, whose messages give the
        unit and, in parentheses, `why` the range is what it is."""
        v = self.raw(name, default)
        if v is None:
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.fail(name, v, "expected a number")
        if not math.isfinite(v):
            raise self.fail(name, v, "must be finite")
        if positive and not v > 0:
            raise self.fail(name, v, "must be > 0")
        if min is not None and v < min:
            raise self.fail(name, v, bound_text(">=", min, unit, why))
        if max is not None and v > max:
            raise self.fail(name, v, bound_text("<=", max, unit, why))
        return float(v)

    def integer(self, name: str, default: Any = REQUIRED, *, min=None, max=INTEGER_MAX) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(name, v, "expected an integer")
        if min is not None and v < min:
            raise self.fail(name, v, f"must be >= {min}")
        if max is not None and v > max:
            raise self.fail(name, v, f"must be <= {max}")
        return v

    def string(self, name: str, default: Any = REQUIRED, *, choices=None) -> str:
        v = self.raw(name, default)
        if v is None:
            return v
        if not isinstance(v, str):
            raise self.fail(name, v, "expected a string")
        if "\0" in v:
            raise self.fail(name, v, "must hold no NUL character")
        if choices is not None and v not in choices:
            raise self.fail(name, v, f"must be one of {sorted(choices)}")
        return v

    def name(self, key: str, default: Any = REQUIRED) -> str:
        """A string that names a file, a folder or an HDF5 dataset: not empty, not '.' or '..',
        without '/' or control characters."""
        v = self.string(key, default)
        why = None
        if not v.strip():
            why = "must not be empty"
        elif v in (".", ".."):
            why = f"{v!r} cannot name a file or an HDF5 dataset"
        elif "/" in v:
            why = "must hold no '/': it names a file or an HDF5 dataset"
        elif any(ord(c) < 32 or ord(c) == 127 for c in v):
            why = "must hold no control characters"
        if why:
            raise self.fail(key, v, why)
        return v

    def boolean(self, name: str, default: Any = REQUIRED) -> bool:
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise self.fail(name, v, "expected true or false")
        return v

    def vector(self, name: str, size: int, default: Any = REQUIRED) -> tuple[float, ...]:
        v = self.raw(name, default)
        if v is None:
            return v
        if not is_numbers(v, size):
            raise self.fail(name, v, f"expected a list of {size} numbers")
        return tuple(float(x) for x in v)

    def table(self, name: str, default: Any = REQUIRED) -> "Table | None":
        v = self.raw(name, default)
        if v is None:
            return None
        return Table(v, self.source, self.key(name))

    def tables(self, name: str) -> list["Table"]:
        v = self.raw(name, [])
        if not isinstance(v, list) or any(not isinstance(x, dict) for x in v):
            raise self.fail(name, v, "expected an array of tables ([[...]])")
        return [Table(x, self.source, f"{self.key(name)}[{k}]") for k, x in enumerate(v)]

    def done(self) -> None:
        """Reject keys that were never read."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            k = unknown[0]
            raise SceneError(
                f"{self.source}: {self.key(k)} = {self.data[k]!r}: unknown key"
                f" (known here: {', '.join(sorted(self.used)) or 'none'})"
            )
