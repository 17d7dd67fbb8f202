"""The effect table: every effect a scene can name, each declared once in its own module
(physics/<effect>/...: EFFECT). Scene loading, the solver's set-up, checkpoints, `kolk bench`
and the scene reference (`kolk effects`, docs/scenes.md) read it; nothing else lists effects.
Adding an effect: its module with an EFFECT and its terms, a line here, a test."""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from sph_core.physics.body_force import gravity
from sph_core.physics.damping import zone
from sph_core.physics.declare import CARRIED, KEPT, WORK, Field, SetUp
from sph_core.physics.density_diffusion import fourtakas
from sph_core.physics.gradient_correction import bonet_lok
from sph_core.physics.shifting import fickian
from sph_core.physics.soil import mohr_coulomb
from sph_core.physics.suspension import chezy
from sph_core.physics import viscosity
from sph_core.physics.turbulence import smagorinsky
from sph_core.physics.xsph import monaghan
from sph_core.schema import SceneError, Table

TABLE = (
    gravity.EFFECT,
    viscosity.EFFECT,
    monaghan.EFFECT,
    smagorinsky.EFFECT,
    mohr_coulomb.EFFECT,
    chezy.EFFECT,
    zone.EFFECT,
    fourtakas.EFFECT,
    bonet_lok.EFFECT,
    fickian.EFFECT,
)
BY_NAME = {e.name: e for e in TABLE}
NEEDS = {e.name: e.needs for e in TABLE if e.needs}

# per-particle arrays of the core step, and those dead at the sort (recomputed after it), which
# serve as the sort's gather buffers
CORE_FIELDS = (Field("acc", 3, KEPT), Field("drho", 0, KEPT), Field("p"), Field("p_rho2"))
BOUNDARY_FIELDS = (Field("vel_visc", 3), Field("stress_grad", 18))  # no-slip walls, extrapolated wall stress
SORT_BUFFERS = ("acc", "p", "p_rho2", "tau_rho2")
READ_AFTER_SORT = ("vel_visc",)  # work arrays the step reads after the sort (the shift pass): sorted too
FIELDS = CORE_FIELDS + BOUNDARY_FIELDS + tuple(f for e in TABLE for f in e.fields)

# the bundles the kernels take (module-level classes, so numba's disk cache finds them again)
EffectRecords = namedtuple("EffectRecords", [e.name for e in TABLE])
FieldArrays = namedtuple("FieldArrays", [f.name for f in FIELDS])


def parse_effects(t: Table | None, dim: int, materials: list, source: str) -> dict:
    """[effects.*] of a scene: name -> parameters, each checked; an absent table is off."""
    out: dict[str, dict] = {}
    if t is None:
        return out
    for name in list(t.data):
        if name not in BY_NAME:
            raise t.fail(name, t.data[name], f"unknown effect (known: {', '.join(sorted(BY_NAME))})")
        effect, e = BY_NAME[name], t.table(name)
        params = out[name] = {}
        for p in effect.params:  # the variant key first: a variant's own keys come after it
            if p.variants and params.get(effect.variant_key) not in p.variants:
                if e.has(p.name):
                    raise e.fail(p.name, e.raw(p.name), f"is a key of {effect.variant_key} = "
                                 + " or ".join(repr(v) for v in p.variants) + " only")
                continue
            params[p.name] = p.read(e, dim)
        if effect.check is not None:
            effect.check(out[name], e, materials, source)
        e.done()
    t.done()
    for name, params in out.items():
        effect = BY_NAME[name]
        for other in effect.needs:
            if other not in out:
                raise SceneError(f"{source}: effects.{name}: needs [effects.{other}] as well")
        variant = effect.variant(params)
        for other in variant.excludes if variant is not None else ():
            if other in out:
                raise SceneError(f"{source}: effects.{name}.{effect.variant_key} = {params[effect.variant_key]!r}: "
                                 f"cannot run with [effects.{other}]")
    return out


def effect_records(scene, setup: SetUp) -> EffectRecords:
    """Each effect's numba record, None where the scene leaves it off."""
    return EffectRecords(*(e.build(setup, scene.effects[e.name]) if e.name in scene.effects else None
                           for e in TABLE))


def active_fields(scene, no_slip: bool, extrapolated: bool) -> set:
    """Names of the per-particle arrays a scene's step uses."""
    names = {f.name for f in CORE_FIELDS}
    names |= {f.name for e in TABLE if e.name in scene.effects for f in e.fields}
    if no_slip:
        names.add("vel_visc")
    if extrapolated:
        names.add("stress_grad")
    return names


class ParticleFields:
    """The per-particle arrays of FIELDS, an inactive one empty ((0,) or (0, components)).
    Attribute access gives an array by name; bundle() the FieldArrays the kernels take."""

    def __init__(self, active: set, n: int):
        self.active = active
        self.arrays = {f.name: np.zeros(self._shape(f, n if f.name in active else 0), f.dtype) for f in FIELDS}

    @staticmethod
    def _shape(f: Field, n: int) -> tuple:
        return (n,) if f.components == 0 else (n, f.components)

    def __getattr__(self, name):
        try:
            return self.__dict__["arrays"][name]
        except KeyError:
            raise AttributeError(name) from None

    def set(self, name: str, a: np.ndarray) -> None:
        self.arrays[name] = a

    def bundle(self) -> FieldArrays:
        return FieldArrays(**self.arrays)

    def names(self, *kinds) -> list[str]:
        return [f.name for f in FIELDS if f.kind in kinds and f.name in self.active]

    def resize(self, n: int) -> None:
        """Work arrays to n particles (their contents are recomputed)."""
        for f in FIELDS:
            a = self.arrays[f.name]
            if f.kind == WORK and a.shape[0] not in (0, n):
                self.arrays[f.name] = np.zeros(self._shape(f, n), f.dtype)

    def keep(self, keep: np.ndarray) -> None:
        """The particles where keep is True, in the arrays that hold per-particle state."""
        for name in self.names(CARRIED, KEPT):
            if self.arrays[name].shape[0] == keep.size:
                self.arrays[name] = self.arrays[name][keep]
        self.resize(int(keep.sum()))

    def state(self) -> dict:
        return {name: self.arrays[name].copy() for name in self.names(CARRIED, KEPT)}

    def restore(self, state: dict, n: int) -> None:
        for name in self.names(CARRIED, KEPT):
            if name in state:
                self.arrays[name] = state[name].copy()
        self.resize(n)


def table() -> dict:
    """The table as data: effect -> doc, seed, needs, fields, parameters (default, unit, doc)."""
    return {e.name: {"doc": e.doc, "seed": e.seed, "needs": list(e.needs), "fields": [f.name for f in e.fields],
                     "variants": {k: {"excludes": list(v.excludes), "doc": v.doc} for k, v in e.variants.items()},
                     "params": {p.name: {"default": p.default_text(), "unit": p.unit, "doc": p.doc,
                                         "choices": list(p.choices), "range": p.range_text(),
                                         "variants": list(p.variants)} for p in e.params}}
            for e in TABLE}


def describe_table() -> str:
    lines = []
    for e in TABLE:
        needs = f" (needs {', '.join(e.needs)})" if e.needs else ""
        lines.append(f"[effects.{e.name}] {e.doc}{needs}; {e.seed}")
        for p in e.params:
            unit = f" [{p.unit}]" if p.unit and p.unit != "1" else ""
            choices = f", one of {', '.join(p.choices)}" if p.choices else ""
            allowed = f", {p.range_text()}" if p.range_text() else ""
            lines.append(f"    {p.name} = {p.default_text()}{unit}: {p.doc}{choices}{allowed}")
    return "\n".join(lines)


def markdown() -> str:
    """The scene reference's table of effects."""
    rows = ["| effect | what | parameters (default, unit, allowed) | needs | seed |", "|---|---|---|---|---|"]
    for e in TABLE:
        params = "; ".join(f"`{p.name}` ({p.default_text()}{', ' + p.unit if p.unit and p.unit != '1' else ''}"
                           f"{', one of ' + ', '.join(p.choices) if p.choices else ''}"
                           f"{', ' + p.range_text() if p.range_text() else ''}): {p.doc}"
                           for p in e.params) or "none"
        rows.append(f"| `[effects.{e.name}]` | {e.doc} | {params} | {', '.join(e.needs) or '-'} | {e.seed} |")
    return "\n".join(rows)
