"""SPH core: water and soil particles and their physics (seed paper sec. 2).

The names below are imported on first use, so that light modules (sph_core.constants,
sph_core.atomic, sph_core.schema) can be imported without the solver and numba. Importing the
package points numba's cache at a folder of this version of the sources (sph_core.jit_cache)."""
from sph_core.jit_cache import use_source_keyed_cache

use_source_keyed_cache()

_LAZY = {"run_scene": "sph_core.run", "Scene": "sph_core.scene", "load_scene": "sph_core.scene",
         "scene_from_dict": "sph_core.scene", "SceneError": "sph_core.schema", "Solver": "sph_core.solver"}

__all__ = ["Scene", "SceneError", "Solver", "load_scene", "run_scene", "scene_from_dict"]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sph_core' has no attribute {name!r}")
