"""Artist controls: a few settings in an animator's words, mapped onto the
paper's parameters by stated rules.

:class:`ArtistControls` holds each control's value, or None for a control
the user has not moved. :func:`apply` gives the parameters a fish is
simulated with: its paper parameters (a preset's, or a technical director's)
with the rule of every moved control applied, in this order:

- **depth preference** ('surface', 'mid_water' or 'bottom') and **depth
  spread** (0-1): ``preferred_depth_fraction`` becomes 0.85, 0.5 or 0.15
  (:data:`DEPTH_FRACTIONS`) and ``depth_spread_fraction`` the spread
  (:data:`DEFAULT_DEPTH_SPREAD` if not moved): outside that band of the
  water's height a kick aims back towards it (:func:`decision.depth_pitch`).
  The spread alone, without a preference, changes nothing.
- **turn tightness** t, 0 (wide, lazy turns) to 1 (tight, sharp turns); 0.5
  keeps the parameters' turning: with g = 4^(t - 0.5) (0.5 to 2), a kick
  turns the body g times as hard (``rotation_radius_m`` / sqrt(g): I = m r^2
  of eq. 9), the turn-rate limit (4.1) is g times as high and the random
  heading change of a free kick a_phi (eq. 4) g times as wide (at most pi).
  It raises the mean turning rate.
- **activity** a, 0 (calm) to 1 (skittish); 0.5 keeps the parameters'
  rhythm: with f = 4^(a - 0.5) (0.5 to 2), every module's mean duration is
  divided by f (the fish decides f times as often); in both transition
  matrices the chance of going into cruise (the cruise column) is divided by
  f^2 and that of braking (the slowdown column) multiplied by f^2, each row
  scaled back to sum to 1; and B_v is multiplied by f (within 1-10). The
  kick force is then solved, as for the cruise speed below, to keep the
  fish's nominal speed (the maximum speed kept; the cruise speed, when that
  is moved too). So a calm fish kicks rarely and gently and cruises; a
  skittish one kicks often and hard and stops short. It raises the bursts
  per second.
- **cruise speed** c, body lengths per second: the kick force ``force_n``
  is set so that the fish's nominal swimming (:func:`nominal_speed`: its
  free matrix's modules at their mean durations, in a straight line,
  through the model's own speed equations) averages c, and the maximum
  speed is raised to at least :data:`PEAK_TO_CRUISE` c so that the kicks can
  reach the peaks such a mean needs. The measured median speed follows c
  (turns, walls and target-oriented swimming make it differ; the README
  gives measured figures).

A control not moved changes nothing: ``apply(p, ArtistControls()) == p``.
The result depends only on the parameters and the controls, never on the
order the controls were moved in.

- **sociality** s, 0 (a loner) to 1 (keeps tightly to its school); 0.5
  keeps the parameters' sociality: below 0.5 the attraction, alignment and
  speed-gain strengths are multiplied by 2s, so 0 takes the fish out of any
  school (it still keeps its body off the others'); above it they move
  from the parameters' towards those of a tight school
  (:data:`TIGHT_SCHOOL`) by 2s - 1, so 1 puts even a solitary fish in a
  school of its kind (and of the others', as far as its
  ``other_kind_weight`` lets it). It raises the polarisation and closes the
  school (tests/core/test_artist.py).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import decision, locomotion, random_streams
from .motion_modules import ACCELERATION, CRUISE, NATURAL_SLOWDOWN, SLOWDOWN
from .parameters import FishParameters, ParameterError

DEPTH_FRACTIONS = {"surface": 0.85, "mid_water": 0.5, "bottom": 0.15}
"""The preferred depth fraction (of the height the fish can reach, from the
bottom) of each depth preference."""
DEPTH_PREFERENCES = tuple(DEPTH_FRACTIONS)
DEFAULT_DEPTH_SPREAD = 0.3
"""The depth spread of a depth preference whose spread was not moved."""

PEAK_TO_CRUISE = 3.0
"""A cruise speed c raises the maximum speed to at least this many times c."""
RATE_RANGE = 4.0
"""Activity and turn tightness scale their parameters by RATE_RANGE^(x - 0.5):
from 1/2 at 0 to 2 at 1."""
SLOWDOWN_GAIN_RANGE = (1.0, 10.0)
"""Activity keeps B_v within the parameter's range."""
_THRUST_SAMPLES = 129
"""Thrusts tried at once when solving for a cruise speed."""
TIGHT_SCHOOL = {"social_attraction_rad": 0.05, "social_alignment_rad": 0.3,
                "social_speed_gain": 1.0}
"""The social strengths of a tight school, sociality 1: the school of
scripts/group_states.py (40 neon tetras: polarisation about 0.7, nearest
neighbour about 1 L)."""


def _control(doc: str, unit: str = "", *, minimum: float | None = None,
             maximum: float | None = None, exclusive_minimum: bool = False,
             neutral: Any = None, choices: tuple[str, ...] = ()):
    """A control field: None (not moved) by default, with its metadata.

    ``neutral`` is the value a user interface shows for a control not moved
    (where the rule changes nothing, or a typical value)."""
    return field(default=None, metadata={
        "doc": doc, "unit": unit, "minimum": minimum, "maximum": maximum,
        "exclusive_minimum": exclusive_minimum, "neutral": neutral,
        "choices": choices})


@dataclass(frozen=True)
class ArtistControls:
    """The artist controls of one fish; None: not moved."""

    cruise_speed_body_lengths_per_s: float | None = _control(
        "The speed the fish swims at on average, in body lengths per second",
        "L/s", minimum=0.0, exclusive_minimum=True, maximum=20.0, neutral=2.0)
    activity: float | None = _control(
        "Calm (0) to skittish (1): how often and how hard the fish kicks; "
        "0.5 keeps the parameters' rhythm", minimum=0.0, maximum=1.0, neutral=0.5)
    turn_tightness: float | None = _control(
        "Wide, lazy turns (0) to tight, sharp ones (1); 0.5 keeps the "
        "parameters' turning", minimum=0.0, maximum=1.0, neutral=0.5)
    depth_preference: str | None = _control(
        "Where in the water the fish keeps to: near the surface, mid-water "
        "or near the bottom", choices=DEPTH_PREFERENCES, neutral="mid_water")
    depth_spread: float | None = _control(
        "How far from its preferred depth the fish ranges freely, as a "
        "fraction of the water's height", minimum=0.0, maximum=1.0,
        neutral=DEFAULT_DEPTH_SPREAD)
    sociality: float | None = _control(
        "A loner (0) to keeping tightly to its school (1): how strongly the "
        "fish gathers with and aligns to its neighbours; 0.5 keeps the "
        "parameters' sociality", minimum=0.0, maximum=1.0, neutral=0.5)

    def moved(self) -> dict[str, Any]:
        """The controls the user moved, by name."""
        return {name: value for name, value in dataclasses.asdict(self).items()
                if value is not None}

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the first invalid control."""
        for spec in control_fields():
            _validate_control(spec, getattr(self, spec.name))


def control_fields() -> tuple[dataclasses.Field, ...]:
    """The fields of :class:`ArtistControls`, in declaration order."""
    return dataclasses.fields(ArtistControls)


def control_names() -> tuple[str, ...]:
    return tuple(spec.name for spec in control_fields())


def controls_from_dict(values: dict[str, Any]) -> ArtistControls:
    """Validated controls from a name -> value mapping (missing: not moved)."""
    unknown = sorted(set(values) - set(control_names()))
    if unknown:
        raise ParameterError(f"unknown artist control(s): {', '.join(unknown)}; the "
                             f"controls are {', '.join(control_names())}")
    controls = ArtistControls(**{name: _canonical(name, value)
                                 for name, value in values.items()})
    controls.validate()
    return controls


def _canonical(name: str, value: Any) -> Any:
    if value is None or name == "depth_preference":
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name}: must be a number, got "
                             f"{type(value).__name__} {value!r}")
    return float(value)


def _validate_control(spec: dataclasses.Field, value: Any) -> None:
    name, meta = spec.name, spec.metadata
    if value is None:
        return
    if meta["choices"]:
        if value not in meta["choices"]:
            raise ParameterError(f"{name}: must be one of {', '.join(meta['choices'])}, "
                                 f"got {value!r}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise ParameterError(f"{name}: must be a finite number, got {value!r}")
    unit = f" {meta['unit']}" if meta["unit"] else ""
    low, high = meta["minimum"], meta["maximum"]
    if low is not None and (value <= low if meta["exclusive_minimum"] else value < low):
        relation = "greater than" if meta["exclusive_minimum"] else "at least"
        raise ParameterError(f"{name}: must be {relation} {low:g}{unit}, got {value:g}")
    if high is not None and value > high:
        raise ParameterError(f"{name}: must be at most {high:g}{unit}, got {value:g}")


# --- the rules ------------------------------------------------------------------

@functools.lru_cache(maxsize=256)
def apply(parameters: FishParameters, controls: ArtistControls) -> FishParameters:
    """The parameters with every moved control's rule applied (module
    docstring), validated. Raises :class:`ParameterError` for invalid
    controls, or a cruise speed the fish cannot swim (it never kicks)."""
    controls.validate()
    changes: dict[str, Any] = {}
    if controls.depth_preference is not None:
        changes["preferred_depth_fraction"] = DEPTH_FRACTIONS[controls.depth_preference]
        changes["depth_spread_fraction"] = (
            DEFAULT_DEPTH_SPREAD if controls.depth_spread is None else controls.depth_spread)
    if controls.turn_tightness is not None:
        g = RATE_RANGE ** (controls.turn_tightness - 0.5)
        changes["rotation_radius_m"] = parameters.rotation_radius_m / math.sqrt(g)
        changes["max_angular_speed_rad_s"] = parameters.max_angular_speed_rad_s * g
        changes["phi_deflection_rad"] = min(math.pi, parameters.phi_deflection_rad * g)
    if controls.sociality is not None:
        changes.update(_social_strengths(parameters, controls.sociality))
    result = parameters.replace(**changes) if changes else parameters
    if controls.activity is not None:
        kept = nominal_speed(parameters)
        result = _with_activity(result, RATE_RANGE ** (controls.activity - 0.5))
        if controls.cruise_speed_body_lengths_per_s is None:
            result = with_cruise_speed(result, kept, raise_max_speed=False)
    if controls.cruise_speed_body_lengths_per_s is not None:
        result = with_cruise_speed(result, controls.cruise_speed_body_lengths_per_s)
    return result


def _social_strengths(parameters: FishParameters, sociality: float) -> dict[str, float]:
    """The attraction, alignment and speed gain at ``sociality`` (module
    docstring)."""
    own = {name: getattr(parameters, name) for name in TIGHT_SCHOOL}
    if sociality <= 0.5:
        return {name: value * 2.0 * sociality for name, value in own.items()}
    share = 2.0 * sociality - 1.0
    return {name: value + share * (TIGHT_SCHOOL[name] - value) for name, value in own.items()}


def _with_activity(parameters: FishParameters, f: float) -> FishParameters:
    durations = tuple(duration / f for duration in parameters.module_duration_s)
    matrices = {}
    for name in ("free_transition", "target_transition"):
        matrix = np.array(getattr(parameters, name), dtype=float)
        matrix[:, CRUISE] /= f * f
        matrix[:, SLOWDOWN] *= f * f
        matrices[name] = (matrix / matrix.sum(axis=1, keepdims=True)).tolist()
    braking = min(SLOWDOWN_GAIN_RANGE[1], max(SLOWDOWN_GAIN_RANGE[0],
                                              parameters.slowdown_translational_gain * f))
    return parameters.replace(module_duration_s=durations,
                              slowdown_translational_gain=braking, **matrices)


def with_cruise_speed(parameters: FishParameters, speed_body_lengths_per_s: float,
                      raise_max_speed: bool = True) -> FishParameters:
    """The parameters with ``force_n`` set so that :func:`nominal_speed` is
    ``speed_body_lengths_per_s`` (the nearest it can be), and (with
    ``raise_max_speed``) the maximum speed at least :data:`PEAK_TO_CRUISE`
    times it."""
    faster = parameters
    if raise_max_speed:
        faster = parameters.replace(max_speed_body_lengths_per_s=max(
            parameters.max_speed_body_lengths_per_s,
            PEAK_TO_CRUISE * speed_body_lengths_per_s))
    limit = _kick_thrust_limit(faster)
    thrust = np.linspace(0.0, limit, _THRUST_SAMPLES)
    speeds = _nominal_speeds(faster, thrust)
    if not speeds[-1] > 0.0:
        raise ParameterError(
            "cruise_speed_body_lengths_per_s: the fish never kicks (its free matrix "
            "never enters acceleration), so no force gives it a cruise speed")
    # The mean speed rises with the thrust: interpolate between the thrusts tried.
    chosen = float(np.interp(speed_body_lengths_per_s, np.maximum.accumulate(speeds), thrust))
    return faster.replace(force_n=chosen * parameters.mass_kg)


def nominal_speed(parameters: FishParameters) -> float:
    """The mean speed (L/s) of the fish's nominal swimming with its kick force.

    Nominal swimming is free swimming along a straight line: the modules of
    :func:`nominal_modules` (the free matrix's choices for a fixed draw),
    each lasting its mean duration, through the closed-form speed of
    :func:`locomotion.segment`: a kick pushes straight ahead with the force
    (capped where its terminal speed is the maximum speed) against the
    kick's drag, natural slowdown glides against the natural drag, cruise
    holds its speed, slowdown brakes with B_v times the drag. The mean is
    taken after the first :data:`NOMINAL_WARM_UP` decisions.
    """
    thrust = min(parameters.force_n / parameters.mass_kg, _kick_thrust_limit(parameters))
    return float(_nominal_speeds(parameters, np.array([thrust]))[0])


NOMINAL_DECISIONS = 240
"""Module decisions of nominal swimming (about a minute of swimming)."""
NOMINAL_WARM_UP = 20
"""Decisions of nominal swimming left out of its mean (it starts at rest)."""
NOMINAL_SEED = 14
"""The seed of nominal swimming's fixed draw of modules."""


def nominal_modules(parameters: FishParameters) -> tuple[np.ndarray, np.ndarray]:
    """(module, seconds) of each decision of nominal swimming: the free
    matrix's choices for the draws of a fish of seed :data:`NOMINAL_SEED`
    (:data:`NOMINAL_DECISIONS` decisions, the first from the initial
    distribution), each lasting its module's mean duration."""
    draws = random_streams.uniform(
        np.repeat(random_streams.stream_keys(np.array([NOMINAL_SEED])), NOMINAL_DECISIONS),
        np.arange(NOMINAL_DECISIONS), random_streams.MODULE_CHOICE)
    initial = decision.cumulative_rows(np.array(parameters.initial_distribution))
    rows = decision.cumulative_rows(np.array(parameters.free_transition))
    modules = np.empty(NOMINAL_DECISIONS, dtype=np.int64)
    module = int(np.sum(draws[0] >= initial[:-1]))
    modules[0] = module
    for index in range(1, NOMINAL_DECISIONS):
        module = int(np.sum(draws[index] >= rows[module, :-1]))
        modules[index] = module
    return modules, np.array(parameters.module_duration_s)[modules]


def _kick_thrust_limit(parameters: FishParameters) -> float:
    gain = parameters.kick_drag_gain
    return float(locomotion.thrust_limit(
        parameters.max_speed_m_s, gain / parameters.glide_time_constant_s,
        gain * _quadratic_drag(parameters)))


def _quadratic_drag(parameters: FishParameters) -> float:
    return float(locomotion.quadratic_drag_per_m(
        parameters.drag_coefficient, parameters.water_density_kg_m3,
        parameters.reference_area_m2, parameters.mass_kg))


def _nominal_speeds(parameters: FishParameters, thrust: np.ndarray) -> np.ndarray:
    """Nominal mean speeds (L/s), :func:`nominal_speed`, for each kick thrust
    (m/s^2) of ``thrust`` (K,) at once; a run of one module is one segment,
    and the mean starts with the first run after the warm-up (or with the
    last run, for a fish whose module stops changing within the warm-up)."""
    modules, seconds = nominal_modules(parameters)
    start = np.flatnonzero(np.r_[True, modules[1:] != modules[:-1]])
    counted_from = min(int(np.searchsorted(start, NOMINAL_WARM_UP)), start.size - 1)
    linear = 1.0 / parameters.glide_time_constant_s
    quadratic = _quadratic_drag(parameters)
    count = thrust.shape[0]
    drag = {}
    for module, gain in ((ACCELERATION, parameters.kick_drag_gain), (NATURAL_SLOWDOWN, 1.0),
                         (SLOWDOWN, parameters.slowdown_translational_gain)):
        drag[module] = (np.full(count, gain * linear),
                        np.full(count, locomotion.inverse_quadratic_drag(gain * quadratic)))
    push = {ACCELERATION: np.minimum(thrust, _kick_thrust_limit(parameters)),
            NATURAL_SLOWDOWN: np.zeros(count), SLOWDOWN: np.zeros(count)}
    speed = np.zeros(count)
    distance = np.zeros(count)
    run_seconds = np.add.reduceat(seconds, start)
    for run, (module, total) in enumerate(zip(modules[start], run_seconds)):
        if run == counted_from:
            distance[:] = 0.0
        if module == CRUISE:                # cruise holds its speed
            distance += speed * total
            continue
        end = _straight_segment(speed, push[module], *drag[module]).at(total)
        distance += end.position[0]
        speed = end.speed
    counted_s = float(run_seconds[counted_from:].sum())
    return distance / counted_s / parameters.body_length_m


def _straight_segment(speed, thrust, linear_drag, inverse_quadratic_drag):
    """The closed-form motion of bodies swimming straight along x."""
    count = speed.shape[0]
    zeros = np.zeros(count)
    body = locomotion.BodyState(
        position=np.zeros((3, count)), forward=np.array((np.ones(count), zeros, zeros)),
        attitude=np.zeros((2, count)), turn_rate=np.zeros((2, count)), speed=speed)
    ones = np.ones(count)
    return locomotion.segment(body, thrust, linear_drag, inverse_quadratic_drag,
                              np.zeros((2, count)), ones, ones, ones)
