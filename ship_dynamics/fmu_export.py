"""Export the ship sway model as an FMI 2.0 co-simulation FMU, built with pythonfmu.

The FMU holds ship_dynamics/fmu_slave.py and, as the package `kolk_ship_model`, verbatim copies
of the model modules below, so it steps with the same code as the native ship (sway.advance_sway).
"""
from __future__ import annotations

import dataclasses
import json
import shutil
import sys
import tempfile
from pathlib import Path

from ship_dynamics.parameters import ShipParameters
from ship_dynamics.power import RATED_POWER

MODEL_MODULES = ("parameters.py", "brix.py", "power.py", "sway.py", "units.py")
"""The modules the FMU bundles; they use the standard library only and import each other relatively."""
BUNDLE_PACKAGE = "kolk_ship_model"  # package name of the bundled model inside the FMU
SLAVE_MODULE = "kolk_ship_sway"  # module name of fmu_slave.py inside the FMU
MODEL_IDENTIFIER = "KolkShipSway"  # the slave class name, and so the FMU's modelIdentifier
START_FILE = "ship_fmu_start.json"  # parameter start values, read by the slave (fmu_slave.START_FILE)

_HERE = Path(__file__).resolve().parent


def export_ship_fmu(
    path: str | Path,
    params: ShipParameters | None = None,
    thruster_power: float = RATED_POWER,
    power_ramp_time: float = 0.0,
) -> Path:
    """Write the ship model as an FMI 2.0 co-simulation FMU to path and return the path.

    params, thruster_power [W] (P_T) and power_ramp_time [s] (linear ramp from 0 W at t = 0; 0 for
    constant power) become the start values of the FMU's parameters.
    """
    from pythonfmu import FmuBuilder

    params = ShipParameters() if params is None else params
    if not thruster_power >= 0.0 or not power_ramp_time >= 0.0:
        raise ValueError(f"thruster_power and power_ramp_time must be >= 0, got {thruster_power}, {power_ramp_time}")
    path = Path(path)
    if path.suffix != ".fmu":
        raise ValueError(f"an FMU file name must end in .fmu, got {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    start = {
        **dataclasses.asdict(params),
        "thruster_power": float(thruster_power),
        "power_ramp_time": float(power_ramp_time),
    }

    with tempfile.TemporaryDirectory(prefix="kolk_fmu_") as staging_dir:
        staging = Path(staging_dir)
        package = staging / BUNDLE_PACKAGE
        package.mkdir()
        (package / "__init__.py").write_text('"""kolk ship sway model, copied from ship_dynamics at export."""\n')
        for module in MODEL_MODULES:
            shutil.copyfile(_HERE / module, package / module)
        script = staging / f"{SLAVE_MODULE}.py"
        shutil.copyfile(_HERE / "fmu_slave.py", script)
        start_file = staging / START_FILE
        start_file.write_text(json.dumps(start, indent=1))
        modules_before = set(sys.modules)
        path_before = list(sys.path)
        try:
            built = FmuBuilder.build_FMU(
                script, dest=path, project_files=[package, start_file], canGetAndSetFMUstate=True,
                canSerializeFMUstate=True
            )
        finally:
            # the builder imports the slave from the staging folder; leave no trace of it behind
            sys.path[:] = path_before
            for name in set(sys.modules) - modules_before:
                if name == SLAVE_MODULE or name.split(".")[0] == BUNDLE_PACKAGE:
                    del sys.modules[name]
    return Path(built)
