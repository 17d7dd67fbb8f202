"""Typed reading of scene tables: every failure names the file, the key and the value."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

_REQUIRED = object()


def is_numbers(v: Any, size: int | None = None) -> bool:
    """A list of finite numbers (no bools), of the given size if any."""
    return (isinstance(v, list) and (size is None or len(v) == size)
            and all(not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x) for x in v))


class SceneError(ValueError):
    """A scene that cannot run; the message is one line naming file, key and value."""


def read_toml(path: str | Path) -> dict:
    """The parsed TOML file; a missing file or bad TOML is a SceneError naming it."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML: {e}") from None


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

    def raw(self, name: str, default: Any = _REQUIRED) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is _REQUIRED:
                raise SceneError(f"{self.source}: {self.key(name)}: required key is missing")
            return default
        return self.data[name]

    def number(self, name: str, default: Any = _REQUIRED, *, positive=False, min=None, max=None) -> float:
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
            raise self.fail(name, v, f"must be >= {min}")
        if max is not None and v > max:
            raise self.fail(name, v, f"must be <= {max}")
        return float(v)

    def integer(self, name: str, default: Any = _REQUIRED, *, min=None) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(name, v, "expected an integer")
        if min is not None and v < min:
            raise self.fail(name, v, f"must be >= {min}")
        return v

    def string(self, name: str, default: Any = _REQUIRED, *, choices=None) -> str:
        v = self.raw(name, default)
        if v is None:
            return v
        if not isinstance(v, str):
            raise self.fail(name, v, "expected a string")
        if choices is not None and v not in choices:
            raise self.fail(name, v, f"must be one of {sorted(choices)}")
        return v

    def boolean(self, name: str, default: Any = _REQUIRED) -> bool:
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise self.fail(name, v, "expected true or false")
        return v

    def vector(self, name: str, size: int, default: Any = _REQUIRED) -> tuple[float, ...]:
        v = self.raw(name, default)
        if v is None:
            return v
        if not is_numbers(v, size):
            raise self.fail(name, v, f"expected a list of {size} numbers")
        return tuple(float(x) for x in v)

    def table(self, name: str, default: Any = _REQUIRED) -> "Table | None":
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
