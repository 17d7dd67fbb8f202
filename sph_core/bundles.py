"""The named bundles the numba kernels take (plain NamedTuples: numba reads their fields by name)."""
from typing import NamedTuple


class ParticleArrays(NamedTuple):
    pos: object
    vel: object
    rho: object
    mass: object
    mat: object
    group: object
    movable: object
    needs_acc: object


class PairLists(NamedTuple):
    """Neighbour lists: particle i's in pairs[start[i] : start[i] + count[i]]; the passes loop
    over particles in the order of spread."""
    start: object
    count: object
    pairs: object
    spread: object


class KernelParams(NamedTuple):
    h: float  # support radius [m]
    sigma: float  # normalisation of eq. 1
    three_d: object  # True in 3D, None in 2D
