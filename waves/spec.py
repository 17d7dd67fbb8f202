"""A validated regular-wave specification, as a scene states it.

The seed (Ulrich & Rung, sec. 4.2, table 1) gives depth, height, period and wavelength for each
wave. Period and wavelength are tied by the dispersion relation (waves.dispersion), so a scene
gives one of them, or both together with `wins` naming the one to keep (NOTES.md item 3: the
seed's short wave, T = 2.5 s with lambda = 10 m in 3 m of water, is impossible).

Scene table keys (a TOML table such as [wave]):
    depth       still-water depth above the paddle pivot [m]          (required; 0.01 to 1e4 m)
    height      wave height H, crest to trough [m]                   (required; below the Miche limit)
    period      wave period T [s]                                     (this and/or wavelength; 0.1 to 100 s)
    wavelength  wavelength L [m]                                      (0.01 to 1e6 m, its period 0.1 to 100 s)
    wins        "period" or "wavelength": which to keep when both are given
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from waves import dispersion, wavemaker
from waves.dispersion import GRAVITY

MISMATCH_TOLERANCE = 0.005  # largest relative wavelength mismatch accepted without `wins` [-]
MICHE_COEFFICIENT = 0.142  # Miche breaking limit H_max = 0.142 L tanh(kh) [-]
_REPORTED_MISMATCH = 1e-9  # smaller relative mismatches are round-off, not worth a warning [-]

_KEYS = ("depth", "height", "period", "wavelength", "wins")
_WINS = ("period", "wavelength")

# What a paddle can make, for any real harbour or laboratory wave: name -> (low, high, unit, why),
# each value > 0 as well. The height's upper bound is the Miche limit (below 0.9 depth).
RANGES = {
    "depth": (0.01, 1.0e4, "m", "a 1 cm flume to the deep ocean"),
    "height": (0.0, None, "m", "up to the Miche breaking limit"),
    "period": (0.1, 100.0, "s", "gravity waves: ripples below 0.1 s are capillary, swell and "
                                "infragravity waves stay below 100 s"),
    "wavelength": (0.01, 1.0e6, "m", "a period of 0.1 to 100 s at any depth"),
}


class WaveSpecError(ValueError):
    """A wave table is malformed: unknown key, wrong type, missing or non-positive value."""


class InconsistentWaveError(WaveSpecError):
    """Period and wavelength both given, they do not fit the depth, and no `wins` key decides."""


@dataclass(frozen=True)
class RegularWave:
    """A linear regular wave: depth h [m], height H [m], period T [s], wavelength L [m].

    Build it with `from_table` or `from_values`, which make T and L consistent with the
    dispersion relation. `kept` says which of T and L the other was derived from; `warning`
    is a message for the caller to print when a given value was overridden, else None.
    """

    depth: float
    height: float
    period: float
    wavelength: float
    kept: str  # "period" or "wavelength"
    warning: str | None = None
    g: float = GRAVITY

    @classmethod
    def from_table(cls, table: Mapping[str, Any], *, source: str = "wave table", g: float = GRAVITY) -> RegularWave:
        """Validate a scene table (see the module docstring); `source` names it in messages."""
        unknown = sorted(set(table) - set(_KEYS))
        if unknown:
            raise WaveSpecError(f"{source}: unknown key(s) {unknown}; allowed keys are {list(_KEYS)}")
        values = {name: _number(table, name, source) for name in ("depth", "height", "period", "wavelength")}
        wins = table.get("wins")
        if wins is not None and wins not in _WINS:
            raise WaveSpecError(f"{source}: wins must be \"period\" or \"wavelength\", got {wins!r}")
        return cls.from_values(**values, wins=wins, source=source, g=g)

    @classmethod
    def from_values(
        cls,
        depth: float | None,
        height: float | None,
        period: float | None = None,
        wavelength: float | None = None,
        wins: str | None = None,
        *,
        source: str = "wave",
        g: float = GRAVITY,
    ) -> RegularWave:
        """Check the values and derive the missing (or overridden) one of period and wavelength."""
        for name, value in (("depth", depth), ("height", height)):
            if value is None:
                raise WaveSpecError(f"{source}: {name} [m] is required")
        if period is None and wavelength is None:
            raise WaveSpecError(f"{source}: give period [s] or wavelength [m] (or both, with wins)")
        if wins is not None and wins not in _WINS:
            raise WaveSpecError(f"{source}: wins must be \"period\" or \"wavelength\", got {wins!r}")
        if (wins == "period" and period is None) or (wins == "wavelength" and wavelength is None):
            raise WaveSpecError(f"{source}: wins = {wins!r} but no {wins} is given")
        for name, value in (("depth", depth), ("height", height), ("period", period), ("wavelength", wavelength)):
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise WaveSpecError(f"{source}: {name} must be finite and positive, got {value!r}")
            problem = None if value is None else range_problem(name, value)
            if problem:
                raise WaveSpecError(f"{source}: {name} {problem}, got {value!r}")

        warning = None
        if period is not None and wavelength is not None:
            warning = _check_pair(period, wavelength, depth, wins, source, g)
            if wins == "wavelength":
                period = None
        if period is not None:
            kept, wavelength = "period", float(dispersion.wavelength_from_period(period, depth, g))
        else:
            kept, period = "wavelength", float(dispersion.period_from_wavelength(wavelength, depth, g))

        if kept == "wavelength" and range_problem("period", period):
            raise WaveSpecError(f"{source}: wavelength {wavelength:g} m gives a period of {period:.4g} s at depth "
                                f"{depth:g} m: the period {range_problem('period', period)}")
        wave = cls(float(depth), float(height), float(period), float(wavelength), kept, warning, g)
        if wave.height >= wave.miche_height:
            raise WaveSpecError(
                f"{source}: height {wave.height:g} m reaches the Miche breaking limit "
                f"0.142 L tanh(kh) = {wave.miche_height:.4g} m for L = {wave.wavelength:.4g} m, "
                f"h = {wave.depth:g} m; such a wave breaks and cannot be generated"
            )
        return wave

    # derived linear-wave quantities
    @property
    def omega(self) -> float:
        """Angular frequency 2 pi / T [rad/s]."""
        return 2.0 * math.pi / self.period

    @property
    def wavenumber(self) -> float:
        """k = 2 pi / L [1/m]."""
        return 2.0 * math.pi / self.wavelength

    @property
    def kh(self) -> float:
        """Relative depth k h [-]."""
        return self.wavenumber * self.depth

    @property
    def celerity(self) -> float:
        """Phase speed c = L / T [m/s]."""
        return self.wavelength / self.period

    @property
    def group_velocity(self) -> float:
        """c_g = n c [m/s]."""
        return float(dispersion.group_velocity_ratio(self.kh)) * self.celerity

    @property
    def steepness(self) -> float:
        """H / L [-]."""
        return self.height / self.wavelength

    @property
    def ursell(self) -> float:
        """Ursell number H L^2 / h^3 [-]."""
        return self.height * self.wavelength**2 / self.depth**3

    @property
    def miche_height(self) -> float:
        """Miche breaking height 0.142 L tanh(kh) [m]."""
        return MICHE_COEFFICIENT * self.wavelength * math.tanh(self.kh)

    def stroke(self, paddle: str) -> float:
        """Linear stroke S [m] (peak-to-peak; flap: at the still-water level) for this wave."""
        return float(wavemaker.stroke_for_height(self.height, self.kh, paddle))

    def flap_angle_amplitude(self) -> float:
        """theta0 = atan(S / 2h) [rad] for a flap hinged at the bottom of the water column."""
        return float(wavemaker.flap_angle_amplitude(self.stroke("flap"), self.depth))


def range_problem(name: str, value: float) -> str | None:
    """Why a positive `value` of `name` (a key of RANGES) is out of its range, or None."""
    low, high, unit, why = RANGES[name]
    if value < low:
        return f"must be >= {low:g} {unit} ({why})"
    if high is not None and value > high:
        return f"must be <= {high:g} {unit} ({why})"
    return None


def _number(table: Mapping[str, Any], name: str, source: str) -> float | None:
    value = table.get(name)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WaveSpecError(f"{source}: {name} must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def _check_pair(period: float, wavelength: float, depth: float, wins: str | None, source: str, g: float) -> str | None:
    """Compare a given (T, L) pair with the dispersion relation at this depth.

    Returns a warning message when they differ; raises InconsistentWaveError when they differ
    by more than MISMATCH_TOLERANCE and `wins` does not say which to keep.
    """
    wavelength_of_period = float(dispersion.wavelength_from_period(period, depth, g))
    period_of_wavelength = float(dispersion.period_from_wavelength(wavelength, depth, g))
    mismatch = wavelength / wavelength_of_period - 1.0
    if abs(mismatch) <= _REPORTED_MISMATCH:
        return None
    deep_limit = float(dispersion.deep_water_wavelength(period, g))
    fitting_depth = float(dispersion.depth_fitting(period, wavelength, g))
    if math.isnan(fitting_depth):
        why = (
            f"wavelength {wavelength:g} m is impossible for period {period:g} s at any depth: "
            f"even the deep-water wavelength g T^2 / (2 pi) is only {deep_limit:.4f} m"
        )
    else:
        why = f"the pair would fit a depth of {fitting_depth:.4g} m, not {depth:g} m"
    facts = (
        f"{source}: period {period:g} s and wavelength {wavelength:g} m do not fit depth {depth:g} m "
        f"(g = {g:g} m/s^2): linear dispersion gives wavelength {wavelength_of_period:.4f} m for "
        f"period {period:g} s, and period {period_of_wavelength:.4f} s for wavelength {wavelength:g} m; "
        f"the given wavelength is {100.0 * mismatch:+.2f} % off; {why}"
    )
    if wins is None:
        if abs(mismatch) > MISMATCH_TOLERANCE:
            raise InconsistentWaveError(
                f"{facts}. Fix: give only one of period and wavelength, or add "
                f"wins = \"period\" (keep {period:g} s, use {wavelength_of_period:.4f} m) or "
                f"wins = \"wavelength\" (keep {wavelength:g} m, use {period_of_wavelength:.4f} s)."
            )
        return f"{facts}. Within the {100.0 * MISMATCH_TOLERANCE:g} % tolerance: keeping the period."
    if wins == "period":
        return f"{facts}. wins = \"period\": keeping {period:g} s, using wavelength {wavelength_of_period:.4f} m."
    return f"{facts}. wins = \"wavelength\": keeping {wavelength:g} m, using period {period_of_wavelength:.4f} s."
