"""The variants of a sweep: the product (or the pairing, `zip`) of each --set key's values, or
the list of a sweep file, each an ordinary `kolk run SCENE --set ...` with its own folder, and
with an ensemble each of them N times, members 1..N-1 started from perturbed positions."""
from __future__ import annotations

import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sph_core.overrides import parse_assignment, parse_value, split_values
from sph_core.schema import SceneError, Table, UsageError, read_toml

PERTURB = 1.0e-6  # an ensemble member's start positions move by up to this share of dx ([scene] perturb)
MAX_VARIANTS = 10_000  # a sweep larger than this is a mistake in its values


@dataclass
class Variant:
    name: str  # also its folder, under the sweep's
    values: dict  # the swept keys and their values
    member: int = 0  # ensemble member; 0 is the unperturbed run
    extra: list = field(default_factory=list)  # (key, value) set for the member's perturbation

    def assignments(self) -> list[tuple[str, Any]]:
        return [*self.values.items(), *self.extra]

    def argv(self, scene: Path, out: Path, options: list[str]) -> list[str]:
        """The `kolk run` command line of this variant (without the program's name)."""
        sets = [a for key, value in self.assignments() for a in ("--set", f"{key}={toml_value(value)}")]
        return ["run", str(scene), *sets, *options, "--out", str(out)]


@dataclass
class Plan:
    scene: Path
    keys: list[str]
    variants: list[Variant]
    zip: bool = False
    ensemble: int = 1
    source: str = "command line"  # or the sweep file


def toml_value(v: Any) -> str:
    """v as a TOML value, which sph_core.overrides.parse_value reads back as v."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k, ensure_ascii=False)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise UsageError(f"--set: {v!r}: a {type(v).__name__} is not a value a scene holds")


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "_".join(_short(x) for x in v)
    return str(v).lower() if isinstance(v, bool) else str(v)


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+=,-]", "-", text)


def variant_names(values: list[dict]) -> list[str]:
    """Folder names from the values: LEAF=VALUE joined by commas, the whole key where two keys
    end alike, exact values where the short ones collide."""
    keys = list(values[0]) if values else []
    leaves = [k.replace(":", ".").split(".")[-1] for k in keys]
    labels = [leaf if leaves.count(leaf) == 1 else k.replace(":", ".") for k, leaf in zip(keys, leaves)]
    for fmt in (_short, toml_value):
        names = [_safe(",".join(f"{label}={fmt(v[k])}" for label, k in zip(labels, keys)) or "base") for v in values]
        if len(set(names)) == len(names):
            return names
    return [f"v{k:04d}" for k in range(len(values))]


def _combine(keys: list[str], lists: list[list], zipped: bool, source: str, ensemble: int = 1) -> list[dict]:
    for key, values in zip(keys, lists):
        texts = [toml_value(v) for v in values]
        if len(set(texts)) < len(texts):
            raise UsageError(f"{source}: --set {key}: a value given twice ({', '.join(texts)}): the variants would be one")
    count = (min(map(len, lists), default=1) if zipped else math.prod(map(len, lists))) * ensemble
    if count > MAX_VARIANTS:
        raise UsageError(f"{source}: {count:,} runs: at most {MAX_VARIANTS:,}")
    if zipped and not keys:
        raise UsageError(f"{source}: --zip pairs the values of the --set keys, and there are none")
    if zipped:
        sizes = {k: len(v) for k, v in zip(keys, lists)}
        if len(set(sizes.values())) > 1:
            raise UsageError(f"{source}: --zip pairs the values, but the keys have different numbers of them: "
                             + ", ".join(f"{k}: {n}" for k, n in sizes.items()))
        rows = list(zip(*lists))
    else:
        rows = list(itertools.product(*lists))
    return [dict(zip(keys, row)) for row in rows]


def _with_ensemble(values: list[dict], names: list[str], ensemble: int, sph: list[str]) -> list[Variant]:
    """Each variant `ensemble` times; member k > 0 perturbed by PERTURB dx with seed k, in the
    plain scene (sph empty) or in each SPH component of a coupled one."""
    out = []
    if sph is None and ensemble > 1:
        raise UsageError("--ensemble: the coupled scene has no SPH component whose particles an ensemble would perturb")
    targets = [f"{c}:" for c in sph] if sph else [""]
    for v, name in zip(values, names):
        for k in range(ensemble):
            extra = [] if k == 0 else [(f"{t}scene.{key}", value) for t in targets
                                       for key, value in (("perturb", PERTURB), ("perturb_seed", k))]
            out.append(Variant(f"{name},m{k}" if ensemble > 1 else name, v, k, extra))
    return out


def sph_components(scene: Path) -> list[str] | None:
    """The SPH components of a coupled scene (None where it has none), [] for a plain scene."""
    data = read_toml(scene)
    if "coupling" not in data:
        return []
    tables = data.get("components", {})
    return [n for n, t in tables.items() if isinstance(t, dict) and t.get("type") == "sph"] or None


def plan_from_options(scene: Path, sets: list[str], zipped: bool, ensemble: int) -> Plan:
    """The plan of `kolk sweep SCENE --set KEY=V1,V2 ...` (ensemble >= 1, checked by the command)."""
    keys, lists = [], []
    for text in sets:
        key, values = parse_assignment(text)
        if key in keys:
            raise UsageError(f"--set {key}: given twice; list all its values in one --set {key}=V1,V2")
        keys.append(key)
        texts = split_values(values)
        if not all(texts):
            raise UsageError(f"--set {key}={values}: an empty value; separate the values by single commas")
        lists.append([parse_value(v) for v in texts])
    if not keys and ensemble == 1:
        raise UsageError("kolk sweep: nothing to sweep: give --set KEY=V1,V2,... or --ensemble N")
    values = _combine(keys, lists, zipped, "kolk sweep", ensemble)
    variants = _with_ensemble(values, variant_names(values), ensemble, sph_components(scene))
    return Plan(scene, keys, variants, zipped, ensemble)


def plan_from_file(path: Path) -> Plan:
    """A sweep file:

        [sweep]
        scene = "../scenes/unberthing_2d.toml"   # relative to this file
        ensemble = 1                             # optional
        zip = false                              # optional: pair the values instead of all combinations
        [sweep.set]                              # each key's values ...
        "components.ship.thruster_power" = [1.0e6, 2.5e6, 4.0e6]
        # ... or the variants one by one, instead of [sweep.set]:
        # [[sweep.variants]]
        # set = {"components.ship.thruster_power" = 1.0e6, "fluid:scene.dx" = 0.8}
    """
    root = Table(read_toml(path), str(path))
    t = root.table("sweep")
    scene = Path(t.string("scene"))
    scene = scene if scene.is_absolute() else path.parent / scene
    ensemble = t.integer("ensemble", 1, min=1)
    zipped = t.boolean("zip", False)
    sets = t.table("set", None)
    listed = t.tables("variants") if t.has("variants") else []
    if (sets is None) == (not listed):
        raise SceneError(f"{path}: sweep: give either [sweep.set] (each key's values) or [[sweep.variants]]")
    if sets is not None:
        keys = list(sets.data)
        lists = [sets.raw(k) for k in keys]
        for k, v in zip(keys, lists):
            if not isinstance(v, list) or not v:
                raise sets.fail(k, v, "expected a list of the key's values, e.g. [1.0e6, 2.5e6]")
        sets.done()
        values = _combine(keys, lists, zipped, str(path), ensemble)
    else:
        if zipped:
            raise t.fail("zip", zipped, "pairs the values of [sweep.set]; [[sweep.variants]] lists each variant already")
        values = []
        for v in listed:
            s = v.raw("set")
            if not isinstance(s, dict) or not s:
                raise v.fail("set", s, "expected a table of dotted keys and their values")
            v.done()
            values.append(dict(s))
        keys = list(dict.fromkeys(k for v in values for k in v))
        values = [{k: v[k] for k in keys if k in v} for v in values]
        for k, v in enumerate(values):
            if list(v) != keys:
                raise SceneError(f"{path}: sweep.variants[{k}].set: every variant must set the same keys ({', '.join(keys)})")
    for key in keys:
        parse_assignment(f"{key}=0")  # the key's shape
    t.done()
    root.done()
    variants = _with_ensemble(values, variant_names(values), ensemble, sph_components(scene))
    return Plan(scene, keys, variants, zipped, ensemble, str(path))


def is_sweep_file(path: Path) -> bool:
    return "sweep" in read_toml(path)
