"""`--set KEY=VALUE`: one value of a parsed scene replaced before the scene is checked.

KEY is a dotted path into the scene's TOML: `scene.dx`, `effects.soil.max_viscosity`; an
array of tables is entered by an element's `name` or its index (`blocks.bed.max`,
`blocks.0.max`), an array of values by index (`blocks.bed.max.1`, the bed's top in 2D). In a
coupled scene `COMPONENT:PATH` is a path into the SPH scene that component names
(`fluid:blocks.bed.max.1`); it goes into the component's `set` table, which the component
applies when it loads that scene (`COMPONENT:scene.dx` is the component's own `dx` key). VALUE is a TOML value (`2.5e6`, `true`, `[0.0, -1.0]`, `"jacobi"`);
a bare word is taken as a string. The last part of a path may be a key the file leaves out
(a default): the scene's own check then accepts or refuses it.
"""
from __future__ import annotations

import copy
import tomllib
from typing import Any, Mapping

from sph_core.schema import UsageError


def parse_value(text: str) -> Any:
    """A TOML value; a bare word (not a number, boolean, string or array) is a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if text.strip() and all(c.isalnum() or c in "_-." for c in text.strip()):
            return text.strip()
        raise UsageError(f"--set value {text!r}: not a TOML value (a number, true/false, \"text\" or [a, b])") from None


def split_values(text: str) -> list[str]:
    """V1,V2,...: split at the commas outside brackets and quotes."""
    parts, depth, quote, start = [], 0, "", 0
    for k, c in enumerate(text):
        if quote:
            quote = "" if c == quote else quote
        elif c in "\"'":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    parts.append(text[start:])
    return [p.strip() for p in parts]


def parse_assignment(text: str) -> tuple[str, str]:
    """KEY=VALUE as (key, value text), the key checked for shape."""
    key, eq, value = text.partition("=")
    key = key.strip()
    if not eq or not key or not value.strip():
        raise UsageError(f"--set {text!r}: expected KEY=VALUE, e.g. scene.dx=0.1 or components.ship.thruster_power=2.5e6")
    target, _, path = key.rpartition(":")
    if any(not part for part in path.split(".")) or (":" in key and not target):
        raise UsageError(f"--set {text!r}: {key!r} is not a dotted path (e.g. scene.dx, fluid:blocks.bed.max.1)")
    return key, value.strip()


def _step(node, part: str, where: str, source: str, last: bool):
    """The child `part` of node (a table or an array), for a message the path up to it."""
    if isinstance(node, dict):
        if part not in node and not last:
            raise UsageError(f"{source}: --set {where}: no table {part!r} there (keys: {', '.join(node) or 'none'})")
        return part
    if isinstance(node, list):
        if part.lstrip("-").isdigit():
            k = int(part)
            if not -len(node) <= k < len(node):
                raise UsageError(f"{source}: --set {where}: index {k} out of range ({len(node)} entries)")
            return k % len(node)
        named = [k for k, item in enumerate(node) if isinstance(item, dict) and item.get("name") == part]
        if len(named) != 1:
            names = [str(item.get("name")) for item in node if isinstance(item, dict) and "name" in item]
            raise UsageError(f"{source}: --set {where}: no single entry named {part!r} "
                             f"(names: {', '.join(names) or 'none'}; or give an index 0..{len(node) - 1})")
        return named[0]
    raise UsageError(f"{source}: --set {where}: {type(node).__name__} value, not a table or an array")


def apply(data: Mapping, path: str, value: Any, source: str = "<scene>") -> dict:
    """A deep copy of data with the value at the dotted path replaced (or added as a last key)."""
    out = copy.deepcopy(dict(data))
    parts = path.split(".")
    node = out
    for k, part in enumerate(parts):
        where = ".".join(parts[: k + 1])
        key = _step(node, part, where, source, last=k == len(parts) - 1)
        if k == len(parts) - 1:
            node[key] = value
        else:
            node = node[key]
    return out


def apply_all(data: Mapping, assignments, source: str = "<scene>") -> dict:
    """data with each (path, value) of assignments applied in turn; a coupled scene's
    COMPONENT:PATH goes into that component's `set` table."""
    out = dict(data)
    for key, value in assignments:
        target, _, path = key.rpartition(":")
        if not target:
            out = apply(out, path, value, source)
            continue
        table = out.get("components", {}).get(target) if isinstance(out.get("components"), dict) else None
        if not isinstance(table, dict):
            names = ", ".join(out.get("components", {})) if isinstance(out.get("components"), dict) else "none"
            raise UsageError(f"{source}: --set {key}: no component {target!r} (components: {names})")
        if table.get("type") != "sph":
            raise UsageError(f"{source}: --set {key}: component {target!r} is of type {table.get('type')!r}; "
                             "COMPONENT:PATH reaches into an SPH component's scene")
        out = copy.deepcopy(out)
        if path == "scene.dx":  # the component's own dx key, which would override its scene's
            out["components"][target]["dx"] = value
        else:
            out["components"][target].setdefault("set", {})[path] = value
    return out


def set_table(table, key: str = "set") -> list[tuple[str, Any]]:
    """The (path, value) pairs of an SPH component's `set` table (a sph_core.schema Table); its
    sub-tables (TOML's dotted keys, effects.xsph.eps = 0.2) are paths, not values."""
    raw = table.raw(key, {})
    if not isinstance(raw, dict):
        raise table.fail(key, raw, "expected a table of dotted paths into the SPH scene and their values")

    def flat(prefix: str, node: dict):
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else k
            yield from flat(path, v) if isinstance(v, dict) else [(path, v)]
    return list(flat("", raw))
