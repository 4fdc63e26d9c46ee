"""Every parameter of one fish, named, with units, and validated.

The paper's symbols map onto the fields of :class:`FishParameters`; each
field's metadata names its group, unit, the paper's symbol and equation, a
one-line description and its valid range. The Blender properties, the preset
loader and the command line are all generated from this one table, so a
parameter is described exactly once.

Angles are radians, lengths metres, times seconds, masses kilograms, forces
newtons. Speed limits and perception ranges are given in body lengths so a
preset scales with the fish it is applied to.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from .motion_modules import MODULE_COUNT, MODULE_NAMES

GROUPS = ("body", "behaviour", "force", "drag", "limits", "perception", "fin")
"""Parameter groups, in the order panels and preset files list them."""


class ParameterError(ValueError):
    """A parameter value is invalid; the message names the parameter and why."""


def _param(default: Any, group: str, unit: str, doc: str, *, symbol: str = "",
           equation: str = "", minimum: float | None = None,
           maximum: float | None = None, exclusive_minimum: bool = False,
           optional: bool = False):
    """A dataclass field carrying the metadata that describes the parameter."""
    metadata = {
        "group": group, "unit": unit, "doc": doc, "symbol": symbol,
        "equation": equation, "minimum": minimum, "maximum": maximum,
        "exclusive_minimum": exclusive_minimum, "optional": optional,
    }
    return field(default=default, metadata=metadata)


# Default transition matrices, rows = current module, columns = next module,
# in the order acceleration, natural slowdown, cruise, slowdown (Table 1).
DEFAULT_FREE_TRANSITION = (
    (0.20, 0.40, 0.30, 0.10),
    (0.35, 0.25, 0.30, 0.10),
    (0.30, 0.30, 0.30, 0.10),
    (0.40, 0.20, 0.30, 0.10),
)
DEFAULT_TARGET_TRANSITION = (
    (0.50, 0.20, 0.15, 0.15),
    (0.60, 0.15, 0.10, 0.15),
    (0.60, 0.15, 0.10, 0.15),
    (0.70, 0.10, 0.10, 0.10),
)
# A fish starts at rest, so it mostly starts by swimming off.
DEFAULT_INITIAL_DISTRIBUTION = (0.70, 0.10, 0.20, 0.00)


@dataclass(frozen=True)
class FishParameters:
    """The complete parameter set of one fish (sections 2.2, 3 and 4)."""

    # --- body -------------------------------------------------------------
    body_length_m: float = _param(
        0.06, "body", "m", "Length of the fish, snout to tail tip",
        symbol="L", equation="2", minimum=0.0, exclusive_minimum=True)
    mass_kg: float = _param(
        0.004, "body", "kg", "Mass of the fish as a rigid body",
        symbol="m", equation="8-9", minimum=0.0, exclusive_minimum=True)
    rotation_radius_m: float = _param(
        0.12, "body", "m",
        "Radius r of I = m r^2 in eq. 9; eq. 9 has no lever arm, so r sets "
        "how quickly the fish turns (larger turns more slowly)",
        symbol="r", equation="9", minimum=0.0, exclusive_minimum=True)

    # --- behaviour: stage 1, the Markov chain over motion modules -----------
    free_transition: tuple[tuple[float, ...], ...] = _param(
        DEFAULT_FREE_TRANSITION, "behaviour", "probability",
        "Transition matrix while swimming freely (row: current module, "
        "column: next)", symbol="p(x_n|x_n-1)", equation="3.2")
    target_transition: tuple[tuple[float, ...], ...] = _param(
        DEFAULT_TARGET_TRANSITION, "behaviour", "probability",
        "Transition matrix while swimming to a target (walls, food)",
        symbol="p(x_n|x_n-1)", equation="3.2, 4.3")
    initial_distribution: tuple[float, ...] = _param(
        DEFAULT_INITIAL_DISTRIBUTION, "behaviour", "probability",
        "Probability of each module at the first decision",
        symbol="p(x_0)", equation="3.2")
    decision_interval_s: float = _param(
        0.5, "behaviour", "s", "Mean time between two module selections",
        equation="3.2", minimum=0.0, exclusive_minimum=True)
    decision_interval_jitter: float = _param(
        0.4, "behaviour", "fraction",
        "Each module lasts interval * (1 + R(jitter)): diversity of duration",
        symbol="R(a)", equation="3.3", minimum=0.0, maximum=0.95)

    # --- force: stage 2, the acceleration module (eqs. 3-11) ----------------
    force_n: float = _param(
        0.0007, "force", "N", "Magnitude of the propulsive force F",
        symbol="r = |F|", equation="5-7", minimum=0.0)
    force_jitter: float = _param(
        0.3, "force", "fraction",
        "Each burst's force is |F| * (1 + R(jitter))", symbol="R(a)",
        equation="3.3", minimum=0.0, maximum=1.0)
    theta_deflection_rad: float = _param(
        0.25, "force", "rad",
        "Vertical deflection range a_theta of the force: pitch diversity",
        symbol="a_theta", equation="3", minimum=0.0, maximum=math.pi / 2)
    phi_deflection_rad: float = _param(
        0.9, "force", "rad",
        "Lateral deflection range a_phi of the force: turning diversity",
        symbol="a_phi", equation="4", minimum=0.0, maximum=math.pi / 2)
    target_theta_deflection_rad: float = _param(
        0.1, "force", "rad",
        "Vertical deflection range around the target direction",
        symbol="a_theta", equation="3, 4.3", minimum=0.0, maximum=math.pi / 2)
    target_phi_deflection_rad: float = _param(
        0.2, "force", "rad",
        "Lateral deflection range around the target direction",
        symbol="a_phi", equation="4, 4.3", minimum=0.0, maximum=math.pi / 2)
    posture_gain: float = _param(
        1.5, "force", "rad/rad",
        "Posture-control bias: theta is raised by gain * (pitch + lead * "
        "pitch rate) so the fish levels out", symbol="posture bias",
        equation="3, 4.3", minimum=0.0)
    steering_lead_s: float = _param(
        0.15, "force", "s",
        "Steering and posture aim at the error minus turn rate * lead, to "
        "avoid overshoot", equation="4.3", minimum=0.0)

    # --- drag (eqs. 12-16) --------------------------------------------------
    water_density_kg_m3: float = _param(
        1000.0, "drag", "kg/m^3", "Density of the water",
        symbol="rho", equation="12", minimum=0.0, exclusive_minimum=True)
    drag_coefficient: float = _param(
        0.09, "drag", "", "Translational drag coefficient",
        symbol="C_D", equation="12-13", minimum=0.0)
    reference_area_m2: float = _param(
        0.0006, "drag", "m^2", "Representative (wetted) area of the fish",
        symbol="S", equation="12", minimum=0.0)
    rotational_drag_coefficient: float = _param(
        0.1, "drag", "", "Drag coefficient of the turning motion",
        symbol="C_D (rotation)", equation="12, 14", minimum=0.0)
    drag_rate_at_rest_per_s: float = _param(
        0.5, "drag", "1/s",
        "Constant drag rate used when the speed is near zero",
        symbol="D", equation="12", minimum=0.0)
    slowdown_translational_gain: float = _param(
        6.0, "drag", "", "Magnification of voluntary translational slowdown",
        symbol="B_v", equation="15", minimum=0.0)
    slowdown_rotational_gain: float = _param(
        3.0, "drag", "", "Magnification of voluntary rotational slowdown",
        symbol="B_omega", equation="16", minimum=0.0)

    # --- physical limits (4.1) ----------------------------------------------
    max_speed_body_lengths_per_s: float = _param(
        6.0, "limits", "L/s", "Maximum swimming speed, in body lengths per s",
        equation="4.1", minimum=0.0, exclusive_minimum=True)
    max_angular_speed_rad_s: float = _param(
        4.0, "limits", "rad/s", "Maximum turning rate",
        equation="4.1", minimum=0.0, exclusive_minimum=True)
    max_pitch_rad: float = _param(
        0.6, "limits", "rad", "Largest nose-up or nose-down angle",
        equation="4.1, 4.3", minimum=0.0, maximum=1.4)

    # --- perception and sensory memory (4.1, 4.2) ---------------------------
    field_of_view_rad: float = _param(
        4.2, "perception", "rad", "Full angle of the field of view",
        equation="4.1", minimum=0.0, exclusive_minimum=True,
        maximum=2 * math.pi)
    wall_perception_body_lengths: float = _param(
        5.0, "perception", "L", "Distance at which a tank wall is perceived",
        equation="4.1", minimum=0.0)
    food_perception_body_lengths: float = _param(
        12.0, "perception", "L", "Distance at which food is perceived",
        equation="4.1", minimum=0.0)
    memory_s: float = _param(
        0.8, "perception", "s", "How long a perceived target stays in memory",
        equation="4.2", minimum=0.0)
    eat_distance_body_lengths: float = _param(
        0.4, "perception", "L", "Food closer than this to the snout is eaten",
        minimum=0.0)

    # --- caudal fin (eqs. 2, 17-18) -----------------------------------------
    stride_coefficient: float = _param(
        0.6, "fin", "L per beat",
        "Distance swum per tail beat, in body lengths: F = U / (k L)",
        symbol="k", equation="2", minimum=0.0, exclusive_minimum=True)
    fin_max_angle_rad: float = _param(
        0.45, "fin", "rad", "Largest caudal fin angle",
        symbol="theta_Fmax", equation="18", minimum=0.0, maximum=math.pi / 2)
    fin_phase_coefficient_rad_per_m: float | None = _param(
        None, "fin", "rad/m",
        "Fin phase per metre swum; empty: 2 pi / (k L) from eq. 2",
        symbol="K_F", equation="17", minimum=0.0, optional=True)

    # --- derived values -----------------------------------------------------
    @property
    def max_speed_m_s(self) -> float:
        """Maximum speed in metres per second."""
        return self.max_speed_body_lengths_per_s * self.body_length_m

    @property
    def fin_phase_rate_rad_per_m(self) -> float:
        """K_F of eq. 17; by default 2 pi / (k L) so F = U / (k L) (eq. 2)."""
        if self.fin_phase_coefficient_rad_per_m is not None:
            return self.fin_phase_coefficient_rad_per_m
        return 2.0 * math.pi / (self.stride_coefficient * self.body_length_m)

    def replace(self, **changes: Any) -> "FishParameters":
        """A copy with some fields changed, validated."""
        unknown = sorted(set(changes) - set(parameter_names()))
        if unknown:
            raise ParameterError(f"unknown parameter(s): {', '.join(unknown)}")
        updated = dataclasses.replace(self, **{
            name: _canonical(name, value) for name, value in changes.items()})
        updated.validate()
        return updated

    def to_dict(self) -> dict[str, Any]:
        """Every parameter by name; matrices as nested lists."""
        result = {}
        for spec in parameter_fields():
            value = getattr(self, spec.name)
            result[spec.name] = _to_plain(value)
        return result

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first invalid parameter."""
        for spec in parameter_fields():
            _validate_field(spec, getattr(self, spec.name))


def parameter_fields() -> tuple[dataclasses.Field, ...]:
    """The dataclass fields of :class:`FishParameters`, in declaration order."""
    return dataclasses.fields(FishParameters)


def parameter_names() -> tuple[str, ...]:
    """Names of every parameter."""
    return tuple(spec.name for spec in parameter_fields())


def fields_in_group(group: str) -> Iterator[dataclasses.Field]:
    """The fields of one group (see :data:`GROUPS`)."""
    return (spec for spec in parameter_fields()
            if spec.metadata["group"] == group)


def matrix_field_names() -> tuple[str, ...]:
    """Names of the 4x4 transition-matrix parameters."""
    return ("free_transition", "target_transition")


def from_dict(values: dict[str, Any], base: FishParameters | None = None
              ) -> FishParameters:
    """Parameters from a name -> value mapping over ``base`` (default values)."""
    return (base or FishParameters()).replace(**values)


def _to_plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_to_plain(item) for item in value]
    return value


def _canonical(name: str, value: Any) -> Any:
    """Matrices and vectors as tuples of floats; scalars as float (or None)."""
    if name in matrix_field_names():
        try:
            return tuple(tuple(float(x) for x in row) for row in value)
        except (TypeError, ValueError) as error:
            raise ParameterError(
                f"{name}: must be a 4x4 matrix of numbers ({error})") from None
    if name == "initial_distribution":
        try:
            return tuple(float(x) for x in value)
        except (TypeError, ValueError) as error:
            raise ParameterError(
                f"{name}: must be a list of 4 numbers ({error})") from None
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(
            f"{name}: must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def _validate_field(spec: dataclasses.Field, value: Any) -> None:
    name = spec.name
    if name in matrix_field_names():
        validate_transition_matrix(value, name)
        return
    if name == "initial_distribution":
        validate_distribution(value, name)
        return
    meta = spec.metadata
    if value is None:
        if meta["optional"]:
            return
        raise ParameterError(f"{name}: a value is required")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(
            f"{name}: must be a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{name}: must be finite, got {value}")
    low, high = meta["minimum"], meta["maximum"]
    if low is not None:
        if meta["exclusive_minimum"] and value <= low:
            raise ParameterError(
                f"{name}: must be greater than {low:g} {meta['unit']}, "
                f"got {value:g}")
        if value < low:
            raise ParameterError(
                f"{name}: must be at least {low:g} {meta['unit']}, "
                f"got {value:g}")
    if high is not None and value > high:
        raise ParameterError(
            f"{name}: must be at most {high:g} {meta['unit']}, got {value:g}")


STOCHASTIC_TOLERANCE = 1e-6
"""How far a row sum may be from 1 and still count as stochastic."""


def validate_transition_matrix(matrix: Any, name: str = "matrix") -> None:
    """Check a 4x4 row-stochastic matrix; the error names the row and sum."""
    array = _as_float_array(matrix, name)
    if array.ndim != 2 or array.shape[0] != array.shape[1]:
        raise ParameterError(
            f"{name}: must be a square matrix, got shape {array.shape}")
    if array.shape != (MODULE_COUNT, MODULE_COUNT):
        raise ParameterError(
            f"{name}: must be {MODULE_COUNT}x{MODULE_COUNT} (one row and "
            f"column per motion module), got {array.shape[0]}x"
            f"{array.shape[1]}")
    for row_index, row in enumerate(array):
        label = f"{name}: row {row_index} ({MODULE_NAMES[row_index]})"
        if not np.all(np.isfinite(row)):
            raise ParameterError(f"{label} contains a value that is not finite")
        if np.any(row < 0):
            raise ParameterError(f"{label} has a negative probability")
        total = float(row.sum())
        if abs(total - 1.0) > STOCHASTIC_TOLERANCE:
            raise ParameterError(f"{label} sums to {total:.6g}, not 1")


def validate_distribution(vector: Any, name: str = "distribution") -> None:
    """Check a probability vector over the four modules."""
    array = _as_float_array(vector, name)
    if array.shape != (MODULE_COUNT,):
        raise ParameterError(
            f"{name}: must have {MODULE_COUNT} entries, got shape "
            f"{array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name}: contains a value that is not finite")
    if np.any(array < 0):
        raise ParameterError(f"{name}: has a negative probability")
    total = float(array.sum())
    if abs(total - 1.0) > STOCHASTIC_TOLERANCE:
        raise ParameterError(f"{name}: sums to {total:.6g}, not 1")


def _as_float_array(value: Any, name: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"{name}: must be numbers arranged as a matrix or vector, got "
            f"{value!r}") from None


def normalize_rows(matrix: Any) -> tuple[tuple[float, ...], ...]:
    """Scale each row to sum to 1; a row of zeros becomes 'stay in module'."""
    array = np.clip(np.asarray(matrix, dtype=float), 0.0, None)
    totals = array.sum(axis=1)
    result = np.where(totals[:, None] > 0,
                      array / np.where(totals > 0, totals, 1.0)[:, None],
                      np.eye(array.shape[0]))
    return tuple(tuple(float(x) for x in row) for row in result)
