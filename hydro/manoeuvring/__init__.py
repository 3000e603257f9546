"""Manoeuvring model: the 4-DOF (surge, sway, roll, yaw) model of Son & Nomoto (1982) for the S-175-type container
ship, steered with rudder and shaft speed; coefficient files, standard manoeuvres (turning circle, zig-zag) and the
drift angle beta0 the seakeeping model takes (docs/theory/manoeuvring.md)."""

from .coefficients import (  # noqa: F401
    BUILTIN_COEFFICIENTS,
    MODEL_SCHEMAS,
    ActuatorLimits,
    CoefficientError,
    ManoeuvringCoefficients,
    coefficients_from_dict,
    load_coefficients,
    loading_from_ship,
)
from .model import (  # noqa: F401
    COMMAND_NAMES,
    COMMAND_UNITS,
    STATE_NAMES,
    STATE_UNITS,
    ManoeuvringModel,
    SeakeepingInputs,
    drift_angle_beta0,
    seakeeping_inputs,
)
from .manoeuvres import (  # noqa: F401
    ManoeuvreResult,
    TurningCircleResult,
    ZigZagResult,
    plot_manoeuvre,
    straight_run_speed,
    turning_circle,
    zigzag,
)
