"""Checkpoints of coupled runs: the master's state (macro step, the exchanged values it feeds the
next step's inputs from), the record of exchanged signals and every component's checkpoint(),
in one HDF5 file written atomically (sph_core.checkpoint.write_tree), so a stopped coupled run
goes on bit for bit. The file names the coupled scene it was written for (a fingerprint of
everything but its end time and output settings); each SPH component checks its own scene."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Mapping

from coupling.master import MasterState, SignalRecord
from sph_core.checkpoint import read_tree, subtree, write_tree
from sph_core.schema import SceneError

KIND = "coupled"
OUTPUT_ONLY = ("vtk",)  # component keys that change what is written, not what is computed
NOT_MODEL = ("end_time", "name", "description", "checkpoint_every")  # [coupling] keys the steps do not read


def fingerprint(data: Mapping) -> str:
    """What the steps of a parsed coupled scene depend on: all of it but [coupling]'s NOT_MODEL
    keys and the components' OUTPUT_ONLY keys."""
    body = {k: v for k, v in data.items() if k not in ("coupling", "components")}
    body["coupling"] = {k: v for k, v in dict(data.get("coupling", {})).items() if k not in NOT_MODEL}
    body["components"] = {name: {k: v for k, v in dict(table).items() if k not in OUTPUT_ONLY}
                          for name, table in dict(data.get("components", {})).items()}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def write_cosim_checkpoint(path: Path, cosim, state: MasterState, record: SignalRecord, write: bool = True) -> None:
    """The master's state, the record and every component's checkpoint() to `path`, atomically;
    on several MPI ranks every rank calls it (an SPH component's checkpoint is collective) and
    the one with `write` (rank 0) writes."""
    tree = {"kind": KIND, "scene": cosim.fingerprint, "master/n": state.n}
    tree.update({f"master/now/{k}": v for k, v in state.now.items()})
    tree.update({f"master/before/{k}": v for k, v in (state.before or {}).items()})
    tree.update({f"record/{k}": v for k, v in record.arrays().items()})
    for name, component in cosim.components.items():
        tree.update({f"components/{name}/{k}": v for k, v in component.checkpoint().items()})
    write_tree(path, tree, write=write)


def read_cosim_checkpoint(path: Path, cosim, record: SignalRecord) -> MasterState:
    """Resume every component of `cosim` (built from the scene the checkpoint was written for)
    and `record` from `path`; returns the master's state to go on from."""
    tree = read_tree(path)
    if tree.get("kind") != KIND:
        raise SceneError(f"{path}: checkpoint of a plain SPH run, not of the coupled scene {cosim.source}")
    if tree.get("scene") != cosim.fingerprint:
        raise SceneError(f"{path}: checkpoint of another coupled scene than {cosim.source}; remove it to start afresh")
    state = MasterState(int(tree["master/n"]), subtree(tree, "master/now"), subtree(tree, "master/before") or None)
    if state.n > cosim.settings.steps:
        raise SceneError(f"{path}: checkpoint at macro step {state.n}, beyond the end of {cosim.source} "
                         f"({cosim.settings.steps} steps); give a later end time (--until)")
    record.restore(subtree(tree, "record"))
    try:
        for name, component in cosim.components.items():
            component.resume(subtree(tree, f"components/{name}"), cosim.settings.start_time)
    except BaseException:
        for component in cosim.components.values():
            component.finalise()
        raise
    return state
