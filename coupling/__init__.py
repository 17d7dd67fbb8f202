"""Components exchanging boundary velocities and forces through a scheduler, and scenes.

The component interface is imported eagerly (it is light); the scheduler, scene loading and the
components wrapping the models (ship, FMU ship, paddle, damping, SPH) only on first use, so that
importing coupling pulls in none of ship_dynamics, waves, fmpy or numba."""
from coupling.component import Component, ComponentError, Port

_LAZY = {"load_cosim": "coupling.cosim", "run_cosim": "coupling.cosim",
         "register_component_type": "coupling.components",
         "ShipSway": "coupling.ship_component", "FmuShip": "coupling.fmu_ship_component",
         "PaddleComponent": "coupling.paddle_component", "LinearDamping": "coupling.damping",
         "SPHComponent": "coupling.sph_component"}

__all__ = ["Component", "ComponentError", "Port", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'coupling' has no attribute {name!r}")
