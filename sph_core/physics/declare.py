"""How an effect declares itself once: its scene name, parameters, what it needs, how its
numba record is built and which per-particle arrays it owns. sph_core.effects lists the
declarations; scene loading, the solver's set-up, checkpoints, `kolk bench` and the scene
reference all read them."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from sph_core.schema import bound_text, number_text

REQUIRED = object()  # a parameter without a default

CARRIED = "carried"  # travels with its particle when the arrays are put in cell order; saved
KEPT = "kept"  # not reordered (recomputed after the sort) but saved and kept on removal
WORK = "work"  # recomputed every step: only resized


@dataclass(frozen=True)
class Param:
    """One key of an [effects.NAME] table."""
    name: str
    default: Any
    unit: str
    doc: str
    kind: str = "number"  # number, vector (dim numbers), choice
    min: float | None = None  # inclusive lower bound
    positive: bool = False  # > 0
    choices: tuple = ()
    pad: bool = False  # a vector padded to 3 numbers (z = 0 in 2D)
    max: float | None = None  # inclusive upper bound; of a vector: of its magnitude
    why: str = ""  # why the bounds are what they are, for the message of a value beyond them
    variants: tuple = ()  # the effect's variants this key belongs to (none: all of them)

    def read(self, table, dim: int):
        default = None if self.default is REQUIRED else self.default
        if self.kind == "vector":
            v = table.vector(self.name, dim) if self.default is REQUIRED else table.vector(self.name, dim, default(dim))
            size = math.hypot(*v)
            if self.max is not None and not size <= self.max:
                raise table.fail(self.name, list(v), f"its magnitude {size:g}{self._unit()} "
                                 + bound_text("<=", self.max, self.unit, self.why))
            return tuple(v) + (0.0,) * (3 - dim) if self.pad else tuple(v)
        if self.kind == "choice":
            return table.string(self.name, default, choices=self.choices)
        bounds = dict(min=self.min, max=self.max, positive=self.positive, unit=self.unit, why=self.why)
        if self.default is REQUIRED:
            return table.number(self.name, **bounds)
        return table.number(self.name, default, **bounds)

    def _unit(self) -> str:
        return f" {self.unit}" if self.unit and self.unit != "1" else ""

    def range_text(self) -> str:
        """The values allowed, for the scene reference: "0 to 1", "> 0", "magnitude <= 1e+04"; "" if any."""
        if self.kind == "vector":
            return "" if self.max is None else f"magnitude <= {number_text(self.max)}"
        low = "> 0" if self.positive and self.min is None else (
            None if self.min is None else f">= {number_text(self.min)}")
        if self.max is None:
            return low or ""
        if self.min is not None:
            return f"{number_text(self.min)} to {number_text(self.max)}"
        return f"{low}, <= {number_text(self.max)}" if low else f"<= {number_text(self.max)}"

    def default_text(self) -> str:
        if self.default is REQUIRED:
            return "required"
        if callable(self.default):
            return str(list(self.default(2))) + " (2D)"
        return repr(self.default) if isinstance(self.default, str) else f"{self.default:g}"


@dataclass(frozen=True)
class Field:
    """A per-particle array an effect owns: (n,) or (n, components)."""
    name: str
    components: int = 0  # 0: a (n,) array
    kind: str = WORK
    dtype: str = "f8"


@dataclass(frozen=True)
class SetUp:
    """What record builders may read besides the scene and the effect's parameters."""
    scene: Any
    h: float  # kernel support radius [m]
    eos: Any  # the Tait record
    v_max: float  # velocity scale of eq. 12 [m/s]
    gravity: tuple  # (gx, gy, gz) of [effects.gravity], zeros without it [m/s^2]


@dataclass(frozen=True)
class Variant:
    """One variant of an effect: its record builder, and the effects it cannot run with."""
    build: Callable[[SetUp, dict], Any]
    excludes: tuple = ()
    doc: str = ""


@dataclass(frozen=True)
class Effect:
    name: str  # [effects.NAME] in a scene
    doc: str  # one line for the scene reference
    record: Callable[[SetUp, dict], Any] | None  # the numba record passed to the kernels
    params: tuple = ()
    needs: tuple = ()  # effects that must be on as well
    fields: tuple = ()  # Field declarations
    check: Callable | None = None  # check(parsed, table, materials, source): raise SceneError
    variant_key: str | None = None  # the parameter that chooses a variant, if any
    variants: dict = field(default_factory=dict)  # variant name -> its Variant
    seed: str = ""  # seed equations, or "not in the seed"
    variable_viscosity: bool = False  # makes mu* vary with the state (walls then take the fluid's)

    def build(self, setup: SetUp, params: dict):
        """The effect's record for the kernels."""
        if self.variant_key is not None:
            return self.variants[params[self.variant_key]].build(setup, params)
        return self.record(setup, params)

    def variant(self, params: dict) -> Variant | None:
        return self.variants[params[self.variant_key]] if self.variant_key is not None else None


def variant(stub, record_type):
    """Decorator: the function is `stub`'s numba implementation for a record of `record_type`
    (None: the effect is off). Kernels call the stub, whose first argument is the record;
    numba picks the implementation by its type at compile time and inlines it, so an off
    effect compiles to nothing."""
    import functools

    from numba import types
    from numba.extending import overload

    def matches(t) -> bool:
        if record_type is None:
            return isinstance(t, types.NoneType)
        return isinstance(t, types.BaseNamedTuple) and t.instance_class is record_type

    def register(impl):
        @functools.wraps(stub)
        def typer(*args):
            if matches(args[0]):
                return impl
        overload(stub, inline="always")(typer)
        return impl
    return register


def term(off):
    """Decorator of a term's stub: `off` (usually a lambda returning the input unchanged, or
    None) is its implementation when the effect is off (record None)."""
    def declare(stub):
        variant(stub, None)(off)
        return stub
    return declare
