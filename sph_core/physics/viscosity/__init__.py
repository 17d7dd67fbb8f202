"""Viscous stress (seed eqs. 5-8): one effect, its law a variant chosen by [effects.viscosity] law.
The terms are declared in newtonian.py (with their off variants); each law's module registers
its implementations of them."""
from sph_core.physics.declare import CARRIED, KEPT, Effect, Field, Param, Variant
from sph_core.physics.viscosity import morris
from sph_core.physics.viscosity.newtonian import newtonian_for

VARIANTS = {
    "newtonian": Variant(newtonian_for, doc="tau = mu* eps with eps of eq. 7; mu* of eq. 8"),
    "morris": morris.VARIANT,
}

EFFECT = Effect(
    "viscosity", "viscous stress of each material's viscosity", None,
    params=(Param("law", "newtonian", "", "viscosity law", kind="choice", choices=tuple(VARIANTS)),),
    fields=(Field("strain", 6, CARRIED), Field("tau_rho2", 6), Field("mu_eff", 0, KEPT)),
    variant_key="law", variants=VARIANTS, seed="eqs. 5-8")
