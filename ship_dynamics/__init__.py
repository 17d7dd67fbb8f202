"""Ship models: sway under a bow thruster (seed sec. 4.1, eqs. 18-21), its FMU export and the FMI layer.

    from ship_dynamics import ShipParameters, export_ship_fmu, terminal_velocity, thruster_thrust
    params = ShipParameters(section_scale=33.4)
    v_max = terminal_velocity(params, thruster_thrust(params, 2.5e6))  # [m/s]
    export_ship_fmu("ship.fmu", params)  # the same model, through FMI 2.0
"""
from ship_dynamics.brix import jet_velocity, thrust, tunnel_area
from ship_dynamics.errors import FmuCheckError, FmuError, FmuStepError
from ship_dynamics.fmu_export import export_ship_fmu
from ship_dynamics.parameters import ShipParameters
from ship_dynamics.power import RATED_POWER, PowerSchedule, constant_power, linear_ramp, power_table
from ship_dynamics.sway import SwayState, advance_sway, terminal_velocity, thruster_thrust, time_constant

__all__ = [
    "FmuCheckError",
    "FmuError",
    "FmuStepError",
    "RATED_POWER",
    "PowerSchedule",
    "ShipParameters",
    "SwayState",
    "advance_sway",
    "constant_power",
    "export_ship_fmu",
    "jet_velocity",
    "linear_ramp",
    "power_table",
    "terminal_velocity",
    "thrust",
    "thruster_thrust",
    "time_constant",
    "tunnel_area",
]
