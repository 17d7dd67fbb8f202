"""Checkpoints: a solver's state (Solver.save_state) and its caller's records in one HDF5 file,
written atomically, so a long run that is stopped goes on from where it was, bit for bit (on
any number of threads). A checkpoint names the scene it was written for (a fingerprint of
everything but the end time, the file name and the output settings): restoring it into
another scene is an error, not a silent mix."""
from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np

from sph_core.output import write_h5
from sph_core.scene import Scene
from sph_core.schema import SceneError

SCALARS = ("t", "steps", "removed")


def fingerprint(scene: Scene) -> str:
    """What the steps depend on: the scene less its end time, source file and vtk output."""
    return hashlib.sha256(repr(replace(scene, end_time=1.0, source="", vtk=False)).encode()).hexdigest()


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
        state.update({k: f.attrs[k].item() for k in SCALARS})
        records = {}
        if "records" in f:
            f["records"].visititems(lambda name, x: records.update({name: x[()]}) if isinstance(x, h5py.Dataset)
                                    else None)
    solver.restore_state(state)
    return records
