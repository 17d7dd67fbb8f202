"""Checkpoints: a solver's state (Solver.save_state) and its caller's records in one HDF5 file,
written atomically, so a long run that is stopped goes on from where it was, bit for bit (on
any number of threads). A checkpoint names the scene it was written for (a fingerprint of
everything but the end time, the file name, the output settings and the neighbour-list skin):
restoring it into another scene is an error, not a silent mix."""
from __future__ import annotations

import hashlib
from dataclasses import fields
from pathlib import Path

import h5py
import numpy as np

from sph_core.output import write_h5
from sph_core.scene import Scene
from sph_core.schema import SceneError

SCALARS = ("t", "steps", "removed", "last_reorder")


# fields that do not change the model: set to these values (end time, file, output) or left out
# (the neighbour-list skin changes the order of sums, not the sums)
NORMALISED = {"end_time": 1.0, "source": "", "vtk": False}
LEFT_OUT = ("skin",)


def fingerprint(scene: Scene) -> str:
    """What the steps depend on: the scene's fields in its repr's form, those of NORMALISED at
    their values there, those of LEFT_OUT left out."""
    body = ", ".join(f"{f.name}={NORMALISED.get(f.name, getattr(scene, f.name))!r}" for f in fields(scene)
                     if f.name not in LEFT_OUT)
    return hashlib.sha256(f"Scene({body})".encode()).hexdigest()


def write_checkpoint(path: Path, solver, records: dict) -> None:
    """The solver's state and `records` (name -> numbers; a name may hold "/") to `path`,
    atomically."""
    state = solver.save_state()
    data = {f"state/{k}": v for k, v in state.items() if k not in SCALARS}
    data.update({f"records/{k}": np.asarray(v, dtype=float) for k, v in records.items()})
    attrs = {k: state[k] for k in SCALARS}
    write_h5(Path(path), data, {**attrs, "scene": fingerprint(solver.scene)})


def read_checkpoint(path: Path, solver) -> dict:
    """Restore `solver` (built from the scene the checkpoint was written for) from `path`;
    returns the records, as arrays."""
    with h5py.File(path, "r") as f:
        if f.attrs["scene"] != fingerprint(solver.scene):
            raise SceneError(f"{path}: checkpoint of another scene than {solver.scene.source} "
                             f"(dx = {solver.scene.dx}); remove it to start afresh")
        state = {k: f["state"][k][()] for k in f["state"]}
        state.update({k: f.attrs[k].item() for k in SCALARS if k in f.attrs})
        records = {}
        if "records" in f:
            f["records"].visititems(lambda name, x: records.update({name: x[()]}) if isinstance(x, h5py.Dataset)
                                    else None)
    solver.restore_state(state)
    return records
