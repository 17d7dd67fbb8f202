"""Scenes built in code for `kolk bench` and the validation cases, at any spacing dx."""
from __future__ import annotations

from sph_core.constants import G

A = 0.05715  # Martin & Moyce column width [m]

# Louvain erosional dam break (seed sec. 3.4, NOTES.md item 2; Fraccarollo & Capart 2002)
LOUVAIN_WATER = (1.0, 0.1)  # column length, height [m]
LOUVAIN_BED = (2.0, 0.06)  # soil bed length, thickness [m]
LOUVAIN_RHO_S = 1540.0  # sediment density [kg/m^3]
LOUVAIN_MU_S = 5000.0  # threshold soil viscosity mu_max [Pa s]
LOUVAIN_PHI = 30.0  # friction angle [deg]: not in the seed; a typical value for the sand


def dambreak_dict(dx: float, effects: dict, end_time: float = 1.0) -> dict:
    """Martin & Moyce column (a x 2a) in a 15a long tank, hydrostatic start."""
    return {
        "scene": {"name": "dambreak_2d", "dim": 2, "dx": dx, "end_time": end_time},
        "domain": {"min": [-4 * dx, -4 * dx], "max": [15 * A + 4 * dx, 3 * A]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1.0e-3}],
        "blocks": [
            {"name": "column", "kind": "box", "material": "water", "min": [0.0, 0.0], "max": [A, 2 * A]},
            {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
             "min": [0.0, 0.0], "max": [15 * A, 3 * A]},
        ],
        "initial": {"hydrostatic_level": 2 * A},
        "effects": effects,
    }


def dambreak3d_dict(dx: float, effects: dict, end_time: float = 1.0) -> dict:
    """A 3D dam break for benchmarks: a 2a x 2a x 2a column in the corner of a 6a x 2a tank
    (walls 2.5a high), hydrostatic start."""
    return {
        "scene": {"name": "dambreak_3d", "dim": 3, "dx": dx, "end_time": end_time},
        "domain": {"min": [-4 * dx] * 3, "max": [6 * A + 4 * dx, 2 * A + 4 * dx, 3 * A]},
        "materials": [{"name": "water", "rho0": 1000.0, "viscosity": 1.0e-3}],
        "blocks": [
            {"name": "column", "kind": "box", "material": "water", "min": [0.0] * 3, "max": [2 * A] * 3},
            {"name": "tank", "kind": "tank", "material": "water", "wall": "tank",
             "min": [0.0] * 3, "max": [6 * A, 2 * A, 2.5 * A]},
        ],
        "initial": {"hydrostatic_level": 2 * A},
        "effects": effects,
    }


LOUVAIN_EFFECTS = ("gravity", "viscosity", "xsph", "turbulence", "soil", "suspension")
# v_max / c. The sand's viscous limit of eq. 17 sets the step (0.2 rho h^2 / mu_s = 8.9e-6 s at
# dx = 0.005 m), 8x below the acoustic limit even at c = 20 v_max, so the halved Mach number
# costs no step and halves the density errors: at dx = 0.01 m the largest |rho/rho0 - 1| in
# 1 s fell from 2.9 % (c = 10 v_max) to 0.97 %, with the same 28,201 steps.
LOUVAIN_MACH = 0.05


def louvain_dict(dx: float, effects=LOUVAIN_EFFECTS, end_time: float = 1.0) -> dict:
    """Water (1.0 x 0.1 m) resting on the left half of a 2.0 x 0.06 m soil bed in a tank with a
    floor and walls of the soil, a layered hydrostatic start; `effects` names those switched on."""
    (lw, hw), (ls, hs) = LOUVAIN_WATER, LOUVAIN_BED
    return {
        "scene": {"name": "louvain", "dim": 2, "dx": dx, "end_time": end_time},
        "domain": {"min": [-4 * dx, -4 * dx], "max": [ls + 4 * dx, 3 * (hs + hw)]},
        "sound": {"v_max": (2 * G * (hs + hw)) ** 0.5, "mach": LOUVAIN_MACH},
        "materials": [
            {"name": "water", "rho0": 1000.0, "viscosity": 1.0e-3},
            {"name": "sand", "rho0": LOUVAIN_RHO_S, "viscosity": 1.0e-3, "friction_angle": LOUVAIN_PHI,
             "cohesion": 0.0, "max_viscosity": LOUVAIN_MU_S},
        ],
        "blocks": [
            {"name": "water", "kind": "box", "material": "water", "min": [0.0, hs], "max": [lw, hs + hw]},
            {"name": "bed", "kind": "box", "material": "sand", "min": [0.0, 0.0], "max": [ls, hs]},
            {"name": "tank", "kind": "tank", "material": "sand", "wall": "tank",
             "min": [0.0, 0.0], "max": [ls, 2.5 * (hs + hw)]},
        ],
        "initial": {"hydrostatic_level": hs + hw},
        "effects": {name: {} for name in effects},
    }
