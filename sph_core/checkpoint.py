"""Checkpoints: a solver's state (Solver.save_state) and its caller's records in one HDF5 file,
written atomically, so a long run that is stopped goes on from where it was, bit for bit (on
any number of threads). A checkpoint names the scene it was written for (a fingerprint of
everything but the end time, the file name, the output settings and the neighbour-list skin):
restoring it into another scene is an error, not a silent mix.

On disk a checkpoint is a flat tree: names with "/" -> arrays, numbers or strings, each one
dataset (write_tree, read_tree); a coupled run's checkpoint holds one subtree per component."""
from __future__ import annotations

import hashlib
import time
from dataclasses import fields
from pathlib import Path

import h5py
import numpy as np

from sph_core.output import write_h5
from sph_core.scene import Scene
from sph_core.schema import SceneError

SCALARS = ("t", "steps", "removed", "last_reorder")
CHECKPOINT = "checkpoint.h5"  # a run's checkpoint, in its output folder (plain and coupled)
CHECKPOINT_EVERY_S = 600.0  # default wall-clock interval between checkpoints [s]


# fields that do not change the model: set to these values (end time, file, output) or left out
# (the neighbour-list skin changes the order of sums, not the sums)
NORMALISED = {"end_time": 1.0, "source": "", "vtk": False, "checkpoint_every": None}
LEFT_OUT = ("skin",)


def fingerprint(scene: Scene) -> str:
    """What the steps depend on: the scene's fields in its repr's form, those of NORMALISED at
    their values there, those of LEFT_OUT left out."""
    body = ", ".join(f"{f.name}={NORMALISED.get(f.name, getattr(scene, f.name))!r}" for f in fields(scene)
                     if f.name not in LEFT_OUT)
    return hashlib.sha256(f"Scene({body})".encode()).hexdigest()


class CheckpointClock:
    """Whether `every` wall seconds (default CHECKPOINT_EVERY_S) have passed since mark()."""

    def __init__(self, every: float | None = None) -> None:
        self.every = CHECKPOINT_EVERY_S if every is None else every
        self.mark()

    def mark(self) -> None:
        self._last = time.monotonic()

    def due(self) -> bool:
        return time.monotonic() - self._last >= self.every


def stopped_status(t: float, why: str, checkpoint: bool = True) -> str:
    """run.json's status of a run that stopped before its end time, with its checkpoint or none."""
    return f"stopped at t = {t:.6g} s {why}; " + ("--resume goes on" if checkpoint else "no checkpoint to go on from")


def write_tree(path: Path, tree: dict, write: bool = True) -> None:
    """{name: array, number or str} to an HDF5 file, one dataset each (a name may hold "/"), atomically;
    a value may be a callable giving it (output.write_h5). write false: drain(tree) instead."""
    if write:
        write_h5(Path(path), tree, {})
    else:
        drain(tree)


def drain(tree: dict) -> None:
    """On the MPI ranks that do not write: the tree's callables called in the order a writer
    calls them (each is their part of a collective gather)."""
    for value in tree.values():
        if callable(value):
            value()


def read_tree(path: Path) -> dict:
    """What write_tree wrote: arrays as arrays, 0-d numbers as Python numbers, strings as str.
    A missing, truncated or foreign file is a one-line SceneError."""
    tree = {}

    def take(name, x):
        if isinstance(x, h5py.Dataset):
            tree[name] = x.asstr()[()] if h5py.check_string_dtype(x.dtype) else (
                x[()].item() if x.shape == () else x[()])
    try:
        with h5py.File(path, "r") as f:
            f.visititems(take)
    except (OSError, ValueError) as e:
        raise SceneError(f"{path}: not a readable checkpoint (truncated or damaged?): {e}") from None
    return tree


def read_names(path: Path, names) -> dict:
    """The string datasets `names` of a checkpoint (None where one is missing or the file is
    unreadable), without reading its particle arrays."""
    out = dict.fromkeys(names)
    try:
        with h5py.File(path, "r") as f:
            for name in names:
                x = f.get(name)
                if isinstance(x, h5py.Dataset) and h5py.check_string_dtype(x.dtype):
                    out[name] = x.asstr()[()]
    except (OSError, ValueError):
        pass
    return out


def subtree(tree: dict, prefix: str) -> dict:
    """The entries of `tree` under prefix/, with the prefix taken off their names."""
    n = len(prefix) + 1
    return {k[n:]: v for k, v in tree.items() if k.startswith(prefix + "/")}


def solver_tree(solver) -> dict:
    """The solver's state (save_state) and its scene's fingerprint, for write_tree (on several
    MPI ranks with gathering callables: write_tree on rank 0, drain on the others)."""
    return {"scene": fingerprint(solver.scene), **solver.save_state()}


def restore_solver(solver, tree: dict, path: Path) -> None:
    """Restore `solver` from what solver_tree gave; a state of another scene is refused."""
    if tree.get("scene") != fingerprint(solver.scene):
        raise SceneError(f"{path}: checkpoint of another scene than {solver.scene.source} "
                         f"(dx = {solver.scene.dx}); remove it to start afresh")
    state = {k: v for k, v in tree.items() if k != "scene"}
    missing = [k for k in SCALARS if k not in state]
    if missing:
        raise SceneError(f"{path}: checkpoint lacks {', '.join(missing)}: written by another kolk version?")
    solver.restore_state(state)


def write_checkpoint(path: Path, solver, records: dict) -> None:
    """The solver's state and `records` (name -> numbers; a name may hold "/") to `path`,
    atomically."""
    tree = {f"state/{k}": v for k, v in solver_tree(solver).items()}
    tree.update({f"records/{k}": np.asarray(v, dtype=float) for k, v in (records or {}).items()})  # None: not rank 0
    write_tree(path, tree, write=solver.halo is None or solver.halo.rank == 0)


def read_checkpoint(path: Path, solver) -> dict:
    """Restore `solver` (built from the scene the checkpoint was written for) from `path`;
    returns the records, as arrays."""
    tree = read_tree(path)
    restore_solver(solver, subtree(tree, "state"), path)
    return {k: np.asarray(v) for k, v in subtree(tree, "records").items()}
