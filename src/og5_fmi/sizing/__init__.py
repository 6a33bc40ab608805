"""Drive sizing per axis: duty cycles, the motor duty of a joint motion, and the checks.

A :class:`DutyCycle` (from a closed-loop simulation or from :func:`motor_duty`, the rigid
transmission with the drive's efficiency law) is checked against a catalogue motor for peak
and RMS torque, speed, the bus-voltage envelope, the inertia ratio, the winding temperature
and, for harmonic-drive actuators, the gear limits (:func:`size_axis`); :func:`select_motor`
picks the smallest suitable candidate and :func:`search_ratio` scans transmission ratios.
Around the motor: ball-screw critical speed, DN, buckling and L10 life and the holding brake
(:mod:`~og5_fmi.sizing.mechanics`), harmonic-drive life (:mod:`~og5_fmi.sizing.gear`),
their data (:mod:`~og5_fmi.sizing.mechanics_data`, ``data/mechanics.toml``) and the best
lead or gear ratio per candidate motor (:mod:`~og5_fmi.sizing.transmission`).
Modules: :mod:`~og5_fmi.sizing.duty`, :mod:`~og5_fmi.sizing.checks`,
:mod:`~og5_fmi.sizing.thermal`, :mod:`~og5_fmi.sizing.gear`, :mod:`~og5_fmi.sizing.axis`,
:mod:`~og5_fmi.sizing.selection`. Around the motor: the speed-dependent S1 and
voltage-limited peak envelopes (:mod:`~og5_fmi.sizing.envelope`), the common DC bus with
regeneration, capacitor, braking resistor and supply (:mod:`~og5_fmi.sizing.bus`) and the
drive (amplifier) sizing (:mod:`~og5_fmi.sizing.amplifier`). How the cases combine into the
duty of the averaging checks: :mod:`~og5_fmi.sizing.duty_definition`.
"""

from og5_fmi.sizing.axis import AxisSizing, SizingMargins, size_axis
from og5_fmi.sizing.checks import (
    CHECK_NAMES,
    DEFAULT_INERTIA_RATIO_LIMIT,
    GEAR_INPUT_SPEED,
    GEAR_MEAN_TORQUE,
    GEAR_MOMENTARY_PEAK,
    GEAR_REPEATED_PEAK,
    INERTIA_RATIO,
    MAX_SPEED,
    OK_RTOL,
    PEAK_TORQUE,
    RMS_TORQUE,
    THERMAL,
    VOLTAGE,
    Check,
    check_inertia_ratio,
    check_max_speed,
    check_peak_torque,
    check_rms_torque,
    check_voltage,
    voltage_torque_limit,
    winding_voltage,
)
from og5_fmi.sizing.closed_loop import (
    LoopCandidate,
    LoopFigures,
    LoopSelection,
    loop_figures,
    select_closed_loop,
    worst_figures,
)
from og5_fmi.sizing.duty import (
    DEFAULT_TRANSITION_SPEED,
    DutyCycle,
    SizingError,
    concatenate,
    motor_duty,
    motor_torque,
    rms,
)
from og5_fmi.sizing.duty_definition import Duty, duty_cycles
from og5_fmi.sizing.gear import (
    GEAR_AVERAGE_INPUT_SPEED,
    GEAR_LIFE,
    GearLifeRating,
    GearVariants,
    check_gear_average_input_speed,
    check_gear_input_speed,
    check_gear_life,
    check_gear_mean_torque,
    check_gear_momentary_peak,
    check_gear_repeated_peak,
    cube_mean_torque,
    gear_life,
    variant_brake,
    variant_motors,
)
from og5_fmi.sizing.mechanics import (
    END_FIXITY,
    HOLDING_BRAKE,
    MECHANICS_CHECK_NAMES,
    SCREW_BUCKLING,
    SCREW_CRITICAL_SPEED,
    SCREW_DN,
    SCREW_LIFE,
    ScrewMechanics,
    check_holding_brake,
    check_screw_buckling,
    check_screw_critical_speed,
    check_screw_dn,
    check_screw_life,
    screw_checks,
)
from og5_fmi.sizing.mechanics_data import Mechanics, default_mechanics_file, load_mechanics
from og5_fmi.sizing.selection import RatioSearch, Selection, search_ratio, select_motor
from og5_fmi.sizing.thermal import (
    ThermalModel,
    ThermalResponse,
    check_thermal,
    estimated_thermal_data,
    thermal_response,
    thermal_runs,
)
from og5_fmi.sizing.transmission import (
    TransmissionChoice,
    TransmissionOption,
    choose_transmission,
    lead_options,
)

__all__ = [
    "CHECK_NAMES", "DEFAULT_INERTIA_RATIO_LIMIT", "DEFAULT_TRANSITION_SPEED",
    "GEAR_INPUT_SPEED", "GEAR_MEAN_TORQUE", "GEAR_MOMENTARY_PEAK", "GEAR_REPEATED_PEAK",
    "INERTIA_RATIO", "MAX_SPEED", "OK_RTOL", "PEAK_TORQUE", "RMS_TORQUE", "THERMAL", "VOLTAGE",
    "AxisSizing", "Check", "DutyCycle", "LoopCandidate", "LoopFigures", "LoopSelection",
    "RatioSearch", "Selection", "SizingError",
    "SizingMargins", "check_gear_input_speed", "check_gear_mean_torque",
    "check_gear_momentary_peak", "check_gear_repeated_peak", "check_inertia_ratio",
    "check_max_speed", "check_peak_torque", "check_rms_torque", "check_thermal",
    "check_voltage", "concatenate", "cube_mean_torque", "loop_figures", "motor_duty",
    "motor_torque", "rms", "search_ratio", "select_closed_loop", "select_motor", "size_axis",
    "thermal_response", "voltage_torque_limit", "winding_voltage", "worst_figures",
    # mechanics around the motor and the transmission choice
    "END_FIXITY", "GEAR_AVERAGE_INPUT_SPEED", "GEAR_LIFE", "HOLDING_BRAKE",
    "MECHANICS_CHECK_NAMES", "SCREW_BUCKLING",
    "SCREW_CRITICAL_SPEED", "SCREW_DN", "SCREW_LIFE", "GearLifeRating", "Mechanics",
    "ScrewMechanics", "TransmissionChoice", "TransmissionOption",
    "check_gear_average_input_speed", "check_gear_life",
    "check_holding_brake", "check_screw_buckling", "check_screw_critical_speed",
    "check_screw_dn", "check_screw_life", "choose_transmission", "default_mechanics_file",
    "gear_life", "lead_options", "load_mechanics", "screw_checks",
    "GearVariants", "variant_brake", "variant_motors",
    # two-node thermal model and the duty definition
    "ThermalModel", "ThermalResponse", "estimated_thermal_data", "thermal_runs",
    "Duty", "duty_cycles",
]
