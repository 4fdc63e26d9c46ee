"""Every parameter of one fish, named, with units, and validated.

The paper's symbols map onto the fields of :class:`FishParameters`; each
field's metadata names its group, unit, the paper's symbol and equation, a
one-line description, its valid range and, for a parameter beyond the paper,
its source. The Blender properties, the preset loader and the command line
are all generated from this one table, so a parameter is described exactly
once.

Angles are radians, lengths metres, times seconds, masses kilograms, forces
newtons. Speed limits, perception ranges and wall distances are given in
body lengths so a preset scales with the fish it is applied to.

Three kinds of field besides plain numbers: the two 4x4 transition matrices
(:func:`matrix_field_names`), the initial distribution over the modules, and
per-module vectors (:func:`vector_field_names`): one value per motion module
of Table 1, in the order acceleration, natural slowdown, cruise, slowdown.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

from .motion_modules import MODULE_COUNT, MODULE_NAMES

GROUPS = ("body", "behaviour", "force", "drag", "limits", "perception",
          "walls", "food", "social", "guides", "fin")
"""Parameter groups, in the order panels and preset files list them."""

SCALAR, MODULE_VECTOR, DISTRIBUTION, MATRIX = ("scalar", "module vector",
                                               "distribution", "matrix")
"""The kinds of parameter field."""


class ParameterError(ValueError):
    """A parameter value is invalid; the message names the parameter and why."""


def _param(default: Any, group: str, unit: str, doc: str, *, symbol: str = "",
           equation: str = "", source: str = "", minimum: float | None = None,
           maximum: float | None = None, exclusive_minimum: bool = False,
           optional: bool = False, kind: str = SCALAR):
    """A dataclass field carrying the metadata that describes the parameter.

    For a per-module vector, ``minimum`` and ``maximum`` bound each entry.
    """
    metadata = {
        "group": group, "unit": unit, "doc": doc, "symbol": symbol,
        "equation": equation, "source": source, "minimum": minimum,
        "maximum": maximum, "exclusive_minimum": exclusive_minimum,
        "optional": optional, "kind": kind,
    }
    return field(default=default, metadata=metadata)


# Default transition matrices, rows = current module, columns = next module,
# in the order acceleration, natural slowdown, cruise, slowdown (Table 1).
# Burst and coast: a kick (acceleration) is mostly followed by a glide
# (natural slowdown), a glide by the next kick.
DEFAULT_FREE_TRANSITION = (
    (0.05, 0.75, 0.12, 0.08),
    (0.75, 0.13, 0.07, 0.05),
    (0.45, 0.35, 0.15, 0.05),
    (0.70, 0.20, 0.10, 0.00),
)
DEFAULT_TARGET_TRANSITION = (
    (0.10, 0.75, 0.10, 0.05),
    (0.85, 0.10, 0.05, 0.00),
    (0.70, 0.20, 0.10, 0.00),
    (0.85, 0.15, 0.00, 0.00),
)
# A fish starts at rest, so it mostly starts by swimming off.
DEFAULT_INITIAL_DISTRIBUTION = (0.70, 0.20, 0.10, 0.00)


@dataclass(frozen=True)
class FishParameters:
    """The complete parameter set of one fish (sections 2.2, 3 and 4)."""

    # --- body -------------------------------------------------------------
    body_length_m: float = _param(
        0.06, "body", "m", "Length of the fish, snout to tail tip",
        symbol="L", equation="2", minimum=0.0, exclusive_minimum=True)
    mass_kg: float = _param(
        0.0043, "body", "kg", "Mass of the fish as a rigid body",
        symbol="m", equation="8-9", minimum=0.0, exclusive_minimum=True)
    body_width_body_lengths: float = _param(
        0.2, "body", "L",
        "Width of the body across its thickest part; two bodies overlap when "
        "their centres are closer than the sum of their half widths",
        source="a slender tetra-shaped fish: estimate", minimum=0.0,
        exclusive_minimum=True, maximum=1.0)
    rotation_radius_m: float = _param(
        0.14, "body", "m",
        "Radius r of I = m r^2 in eq. 9; eq. 9 has no lever arm, so r sets "
        "how sharply a kick turns the fish (larger turns more gently)",
        symbol="r", equation="9", minimum=0.0, exclusive_minimum=True)

    # --- behaviour: stage 1, the Markov chain over motion modules -----------
    free_transition: tuple[tuple[float, ...], ...] = _param(
        DEFAULT_FREE_TRANSITION, "behaviour", "probability",
        "Transition matrix while swimming freely (row: current module, "
        "column: next)", symbol="p(x_n|x_n-1)", equation="3.2", kind=MATRIX)
    target_transition: tuple[tuple[float, ...], ...] = _param(
        DEFAULT_TARGET_TRANSITION, "behaviour", "probability",
        "Transition matrix while swimming to a target (walls, food)",
        symbol="p(x_n|x_n-1)", equation="3.2, 4.3", kind=MATRIX)
    initial_distribution: tuple[float, ...] = _param(
        DEFAULT_INITIAL_DISTRIBUTION, "behaviour", "probability",
        "Probability of each module at the first decision",
        symbol="p(x_0)", equation="3.2", kind=DISTRIBUTION)
    module_duration_s: tuple[float, ...] = _param(
        (0.15, 0.45, 0.6, 0.3), "behaviour", "s",
        "Mean duration of each module: the kick (acceleration) and the "
        "glides (natural slowdown, cruise, slowdown) are timed separately",
        equation="3.2", source="Calovi et al. 2018: a short active kick, "
        "then a passive glide", minimum=0.0, exclusive_minimum=True,
        kind=MODULE_VECTOR)
    module_duration_jitter: tuple[float, ...] = _param(
        (0.4, 0.5, 0.5, 0.4), "behaviour", "fraction",
        "Each module lasts its mean duration * (1 + R(jitter)): diversity "
        "of timing", symbol="R(a)", equation="3.3", minimum=0.0,
        maximum=0.95, kind=MODULE_VECTOR)

    # --- force: stage 2, the acceleration module (eqs. 3-11) ----------------
    force_n: float = _param(
        0.013, "force", "N", "Magnitude of the propulsive force F of a kick",
        symbol="r = |F|", equation="5-7", minimum=0.0)
    force_jitter: float = _param(
        0.3, "force", "fraction",
        "Each kick's force is |F| * (1 + R(jitter))", symbol="R(a)",
        equation="3.3", minimum=0.0, maximum=1.0)
    theta_deflection_rad: float = _param(
        0.15, "force", "rad",
        "Vertical deflection range a_theta of a free kick's aim: pitch "
        "diversity", symbol="a_theta", equation="3", minimum=0.0,
        maximum=math.pi / 2)
    phi_deflection_rad: float = _param(
        0.8, "force", "rad",
        "Lateral deflection range a_phi of a free kick's aim: turning "
        "diversity", symbol="a_phi", equation="4", minimum=0.0,
        maximum=math.pi)
    target_theta_deflection_rad: float = _param(
        0.05, "force", "rad",
        "Vertical deflection range of a kick's aim around the target",
        symbol="a_theta", equation="3, 4.3", minimum=0.0, maximum=math.pi / 2)
    target_phi_deflection_rad: float = _param(
        0.15, "force", "rad",
        "Lateral deflection range of a kick's aim around the target",
        symbol="a_phi", equation="4, 4.3", minimum=0.0, maximum=math.pi)
    steering_gain: float = _param(
        2.0, "force", "rad/rad",
        "A kick deflects its force by this multiple of the yaw still to turn "
        "(phi of eq. 4, at most 90 degrees): a fish far off its aim turns "
        "before it pushes forward", symbol="a_phi bias", equation="4, 4.3",
        minimum=0.0)
    posture_gain: float = _param(
        1.5, "force", "rad/rad",
        "Posture-control bias: theta is raised by gain * (pitch - commanded "
        "pitch + lead * pitch rate), so the fish settles at the pitch its "
        "kick aims at", symbol="posture bias", equation="3, 4.3",
        minimum=0.0)
    steering_lead_s: float = _param(
        0.07, "force", "s",
        "A kick steers at its aim minus turn rate * lead, so the turn "
        "stops on the aim instead of overshooting it", equation="4, 4.3",
        minimum=0.0)
    preferred_depth_fraction: float | None = _param(
        None, "force", "fraction",
        "Height in the water the fish prefers, as a fraction of the height "
        "its centre can reach (0 the bottom, 1 the surface); outside its "
        "depth band a kick's aim pitches towards it. Empty: no preference, "
        "a free kick aims level (the paper)", symbol="posture bias",
        equation="3, 4.3", source="artist control (issue 14): the posture "
        "bias of 4.3 aims at a depth instead of at level; fish keep to "
        "species-typical depths (Nakadai et al.: little depth range)",
        minimum=0.0, maximum=1.0, optional=True)
    depth_spread_fraction: float = _param(
        0.3, "force", "fraction",
        "Width of the depth band around the preferred depth in which the "
        "fish swims level, as a fraction of the height it can reach",
        equation="3, 4.3", source="artist control (issue 14)", minimum=0.0,
        maximum=1.0)
    depth_approach_body_lengths: float = _param(
        4.0, "force", "L",
        "Outside its depth band a kick aims at the pitch that would reach "
        "the band over this horizontal distance (the pitch limit holds)",
        equation="3, 4.3", source="artist control (issue 14)", minimum=0.0,
        exclusive_minimum=True)

    # --- drag (eqs. 12-16) --------------------------------------------------
    water_density_kg_m3: float = _param(
        1000.0, "drag", "kg/m^3", "Density of the water",
        symbol="rho", equation="12", minimum=0.0, exclusive_minimum=True)
    drag_coefficient: float = _param(
        0.02, "drag", "", "Translational drag coefficient (quadratic drag)",
        symbol="C_D", equation="12-13", minimum=0.0)
    reference_area_m2: float = _param(
        0.0018, "drag", "m^2", "Representative (wetted) area of the fish",
        symbol="S", equation="12", minimum=0.0)
    glide_time_constant_s: float = _param(
        0.8, "drag", "s",
        "Time constant tau0 of the linear part of the drag: a slow glide "
        "decays as exp(-t / tau0); the drag rate is 1/tau0 plus the "
        "quadratic drag of eq. 12", symbol="D at rest = 1/tau0",
        equation="12-13", source="Calovi et al. 2018: v(t) = v0 exp(-t / "
        "0.8 s) during a coast", minimum=0.0, exclusive_minimum=True)
    kick_drag_gain: float = _param(
        4.0, "drag", "",
        "Drag while kicking, as a multiple of the gliding drag: the beating "
        "body is draggier than the straight one, so a kick's speed "
        "approaches a terminal value", equation="12-13",
        source="Wu et al. 2007: drag while bursting about 4 times the drag "
        "while coasting", minimum=0.0, exclusive_minimum=True, maximum=10.0)
    rotational_drag_rate_per_s: float = _param(
        15.0, "drag", "1/s",
        "Rate at which a turn dies out once nothing drives it (the constant "
        "D_omega of eq. 14)", symbol="D_omega", equation="12, 14",
        minimum=0.0, exclusive_minimum=True)
    slowdown_translational_gain: float = _param(
        2.5, "drag", "",
        "Voluntary slowdown: the drag rate is this multiple of the natural "
        "one, so braking is firm but never a spike", symbol="B_v",
        equation="15", minimum=1.0, maximum=10.0)
    slowdown_rotational_gain: float = _param(
        3.0, "drag", "",
        "Voluntary slowdown: turns die out this many times faster",
        symbol="B_omega", equation="16", minimum=1.0, maximum=10.0)

    # --- physical limits (4.1) ----------------------------------------------
    max_speed_body_lengths_per_s: float = _param(
        8.0, "limits", "L/s", "Maximum swimming speed, in body lengths per s",
        equation="4.1", minimum=0.0, exclusive_minimum=True)
    max_angular_speed_rad_s: float = _param(
        6.0, "limits", "rad/s", "Maximum turning rate",
        equation="4.1", minimum=0.0, exclusive_minimum=True)
    max_pitch_rad: float = _param(
        0.5, "limits", "rad", "Largest nose-up or nose-down angle",
        equation="4.1, 4.3", minimum=0.0, maximum=1.4)

    # --- perception and sensory memory (4.1, 4.2) ---------------------------
    field_of_view_rad: float = _param(
        4.2, "perception", "rad", "Full angle of the field of view",
        equation="4.1", minimum=0.0, exclusive_minimum=True,
        maximum=2 * math.pi)
    memory_s: float = _param(
        0.8, "perception", "s", "How long a perceived target stays in memory",
        equation="4.2", minimum=0.0)

    # --- walls (4.1, 4.3) ---------------------------------------------------
    wall_perception_body_lengths: float = _param(
        3.0, "walls", "L",
        "Perpendicular distance at which the glass is perceived (a "
        "stimulus: target-oriented swimming)", equation="4.1", minimum=0.0)
    wall_interaction_body_lengths: float = _param(
        2.0, "walls", "L",
        "Range l_w of the wall's repulsion, f_w(d) = exp(-(d / l_w)^2)",
        equation="4.3", source="Calovi et al. 2018: l_w about 6 cm for a "
        "3-4 cm tetra", minimum=0.0, exclusive_minimum=True)
    wall_repulsion_rad: float = _param(
        1.2, "walls", "rad",
        "Heading change gamma_w of a kick at the glass, times f_w(d) "
        "sin(theta_w) (1 + 0.7 cos 2 theta_w) (theta_w: angle of incidence)",
        equation="4.3", source="form from Calovi et al. 2018; strength "
        "tuned so fish keep off the glass of a small tank", minimum=0.0)
    wall_lookahead_s: float = _param(
        0.6, "walls", "s",
        "A glide towards the glass ends (the fish kicks, or brakes) when it "
        "would reach the glass within this time", equation="4.3",
        source="tuned so fish turn before the glass, not at it", minimum=0.0)
    wall_random_damping: float = _param(
        0.67, "walls", "fraction",
        "Random turning is weaker near a wall: a_phi * (1 - damping * f_w)",
        equation="4, 4.3", source="Calovi et al. 2018: gamma_R (1 - alpha "
        "f_w), alpha about 2/3", minimum=0.0, maximum=1.0)

    # --- food (4.1-4.3) -----------------------------------------------------
    food_perception_body_lengths: float = _param(
        5.0, "food", "L", "Distance at which food is perceived",
        equation="4.1", minimum=0.0)
    eat_distance_body_lengths: float = _param(
        0.4, "food", "L", "Food closer than this to the snout is eaten",
        minimum=0.0)
    food_chase_s: float = _param(
        6.0, "food", "s",
        "Longest chase of one food particle without eating it; then the "
        "fish gives up and swims freely", equation="4.3", minimum=0.0,
        exclusive_minimum=True)
    food_satiation_s: float = _param(
        8.0, "food", "s",
        "After eating, or giving up a chase, the fish ignores food this "
        "long", equation="4.3", minimum=0.0)

    # --- neighbours (Calovi et al. 2018, Jiang et al. 2017) ------------------
    social_attraction_rad: float = _param(
        0.0, "social", "rad",
        "Attraction gamma_Att: a kick turns towards neighbours farther than "
        "the preferred distance, away from nearer ones (0: ignores them)",
        source="Calovi et al. 2018: gamma_Att F_Att(d) O_Att(psi) E_Att(dphi)",
        minimum=0.0)
    social_alignment_rad: float = _param(
        0.0, "social", "rad",
        "Alignment gamma_Ali: a kick turns towards its neighbours' heading "
        "(0: ignores their heading)",
        source="Calovi et al. 2018: gamma_Ali F_Ali(d) O_Ali(dphi) E_Ali(psi)",
        minimum=0.0)
    social_speed_gain: float = _param(
        0.0, "social", "",
        "How strongly a kick's force follows the neighbours ahead and behind: "
        "force * exp(gain * mean(F_Att(d) cos psi)), within 1/2 and 2 times",
        source="Katz et al. 2011: schooling fish keep front and back "
        "neighbours mostly by speed", minimum=0.0, maximum=5.0)
    social_neighbours: float = _param(
        2.0, "social", "fish",
        "How many neighbours a kick follows: the one or two with the largest "
        "effect", source="Jiang et al. 2017: fish react mainly to one or two "
        "neighbours at a time", minimum=1.0, maximum=8.0)
    social_distance_body_lengths: float = _param(
        1.0, "social", "L",
        "Preferred distance d0: attraction beyond it, repulsion inside it",
        source="Calovi et al. 2018: d0 about 3 cm for a 3-4 cm tetra",
        minimum=0.0, exclusive_minimum=True)
    attraction_range_body_lengths: float = _param(
        6.7, "social", "L",
        "Range l_Att over which attraction fades, F_Att = ((d - d0) / d0) / "
        "(1 + (d / l_Att)^2)", source="Calovi et al. 2018: l_Att about 20 cm "
        "for a 3 cm fish", minimum=0.0, exclusive_minimum=True)
    alignment_range_body_lengths: float = _param(
        6.7, "social", "L",
        "Range l_Ali of alignment, F_Ali = exp(-(d / l_Ali)^2)",
        source="Calovi et al. 2018: l_Ali about 20 cm for a 3 cm fish",
        minimum=0.0, exclusive_minimum=True)
    neighbour_range_body_lengths: float = _param(
        10.0, "social", "L",
        "Neighbours farther than this are not seen", equation="4.1",
        minimum=0.0, exclusive_minimum=True)
    other_kind_weight: float = _param(
        1.0, "social", "fraction",
        "How much fish of another kind (another preset) count as neighbours: "
        "1 as much as its own kind, 0 not at all (a species that follows only "
        "its own kind)", minimum=0.0, maximum=1.0)
    personal_space_body_lengths: float = _param(
        0.0, "social", "L",
        "A body ahead closer than this makes the fish brake and turn away, so "
        "bodies do not run into each other (0: the fish ignores other bodies)",
        source="tuned: below the preferred distance, above a body's width",
        minimum=0.0)

    # --- guides and paths (directing the shot) --------------------------------
    guide_weight: float = _param(
        0.8, "guides", "fraction",
        "How strongly a guide or a path competes with what the fish would do "
        "anyway (swim on, chase food, follow its school): 1 only the guide, "
        "times the guide's keyed influence", equation="4.3", minimum=0.0,
        maximum=1.0)
    guide_arrival_body_lengths: float = _param(
        2.0, "guides", "L",
        "Arrival radius: within it of its point the fish has arrived and "
        "swims freely until the guide moves on", minimum=0.0,
        exclusive_minimum=True)
    guide_speed_gain: float = _param(
        1.0, "guides", "",
        "How much harder a fish swims to catch up with its guide: a kick's "
        "force and a cruise's speed times 1 + gain * (gap / arrival radius - 1), "
        "at most twice (0: at its own pace however far behind)",
        source="directing control, not from a paper: the catch-up mirrors "
        "Katz et al. 2011's speed-keeping of a fish behind its neighbours",
        minimum=0.0, maximum=5.0)
    guide_lead_s: float = _param(
        0.5, "guides", "s",
        "A fish aims where its guide will be this long from now, so a group "
        "swims around a moving guide instead of trailing it (0: at where it is)",
        source="directing control, not from a paper", minimum=0.0, maximum=5.0)
    guide_spread: float = _param(
        0.5, "guides", "fraction",
        "Each fish aims at its own point, up to this fraction of the arrival "
        "radius from the guide, so a group spreads around it", minimum=0.0,
        maximum=1.0)
    path_lookahead_body_lengths: float = _param(
        3.0, "guides", "L",
        "On a path, the fish aims this far ahead of its nearest point on it",
        minimum=0.0, exclusive_minimum=True)
    path_spread: float = _param(
        0.6, "guides", "fraction",
        "Each fish swims at its own lateral offset, up to this fraction of "
        "the path's tube radius", minimum=0.0, maximum=1.0)

    # --- caudal fin (eqs. 2, 17-18) -----------------------------------------
    stride_coefficient: float = _param(
        0.6, "fin", "L per beat",
        "Distance swum per tail beat, in body lengths: F = U / (k L)",
        symbol="k", equation="2", minimum=0.0, exclusive_minimum=True)
    fin_max_angle_rad: float = _param(
        0.38, "fin", "rad", "Largest caudal fin angle",
        symbol="theta_Fmax", equation="18", minimum=0.0, maximum=math.pi / 2)
    fin_phase_coefficient_rad_per_m: float | None = _param(
        None, "fin", "rad/m",
        "Fin phase per metre swum; empty: 2 pi / (k L) from eq. 2",
        symbol="K_F", equation="17", minimum=0.0, optional=True)
    tail_amplitude: tuple[float, ...] = _param(
        (1.0, 0.04, 0.6, 0.04), "fin", "fraction",
        "Tail-beat amplitude in each module, as a fraction of theta_Fmax: "
        "full in a kick, steady in cruise, the body held straight in glides",
        equation="18", source="Videler & Weihs 1982: the body is held "
        "straight during a glide", minimum=0.0, maximum=1.0,
        kind=MODULE_VECTOR)
    tail_rise_s: float = _param(
        0.03, "fin", "s",
        "Time constant of the tail amplitude rising when a kick starts",
        equation="18", minimum=0.0, exclusive_minimum=True)
    tail_fall_s: float = _param(
        0.05, "fin", "s",
        "Time constant of the tail amplitude falling when a glide starts",
        equation="18", minimum=0.0, exclusive_minimum=True)

    # --- body wave, turning posture and pectoral fins (beyond the paper) ----
    wave_amplitude_head: float = _param(
        0.02, "fin", "L",
        "Body-wave lateral amplitude at the snout, c0 of A(x)/L = c0 + c1 x + "
        "c2 x^2 (x = s/L from the snout), at full tail amplitude",
        source="Maertens et al. 2017, J. Fluid Mech.: carangiform envelope "
        "0.02 - 0.0825 x + 0.1625 x^2", minimum=0.0, maximum=0.2)
    wave_amplitude_linear: float = _param(
        -0.0825, "fin", "L",
        "Body-wave amplitude envelope, c1 of A(x)/L = c0 + c1 x + c2 x^2",
        source="Maertens et al. 2017, J. Fluid Mech.", minimum=-0.5, maximum=0.5)
    wave_amplitude_quadratic: float = _param(
        0.1625, "fin", "L",
        "Body-wave amplitude envelope, c2 of A(x)/L = c0 + c1 x + c2 x^2; an "
        "eel-like fish grows about linearly (c2 near 0)",
        source="Maertens et al. 2017, J. Fluid Mech.", minimum=-0.5, maximum=0.5)
    wavelength_body_lengths: float = _param(
        1.0, "fin", "L",
        "Length of the body wave travelling from head to tail",
        source="Maertens et al. 2017 (about 1 L); trout 0.76 L (Webb 1971)",
        minimum=0.3, maximum=5.0)
    turn_bend_s: float = _param(
        0.25, "fin", "s",
        "The spine bends into a turn by this times the yaw rate, from snout "
        "to tail (a body on its path would bend by yaw rate x L / U, 0.5 s "
        "at 2 L/s; half of that reads as a bend without a kink)",
        source="an animator's choice below the path's curvature",
        minimum=0.0, maximum=5.0)
    max_turn_bend_rad: float = _param(
        1.0, "fin", "rad",
        "Largest bend of the spine into a turn, snout to tail: the C-bend "
        "of a sharp kick", source="Domenici & Blake 1997, J. Exp. Biol. "
        "200:1165: stage-1 C-bends of fast starts", minimum=0.0,
        maximum=math.pi)
    bank_gain_s: float = _param(
        0.04, "fin", "s",
        "The body rolls into a turn by this times the yaw rate",
        source="an animator's choice (FishSim leans its fish into turns); "
        "no measured source", minimum=0.0, maximum=1.0)
    max_bank_rad: float = _param(
        0.35, "fin", "rad", "Largest roll into a turn",
        source="an animator's choice; no measured source", minimum=0.0,
        maximum=math.pi / 2)
    pectoral_fold_rad: float = _param(
        1.0, "fin", "rad",
        "How far the pectoral fins sweep back from the rig's rest pose "
        "when pressed against the body",
        source="Videler & Hess 1984: paired fins pressed against the body "
        "in steady swimming", minimum=0.0, maximum=math.pi / 2)
    pectoral_spread: tuple[float, ...] = _param(
        (0.0, 0.4, 0.0, 1.0), "fin", "fraction",
        "How far the pectoral fins are spread in each module, 0 pressed "
        "back, 1 the rest pose: pressed in kicks and cruise, spread to brake "
        "in voluntary slowdown",
        source="Videler & Hess 1984 (pressed in steady swimming); Higham et "
        "al. 2005, J. Exp. Biol. 208: bluegill brake with their pectoral fins",
        minimum=0.0, maximum=1.0, kind=MODULE_VECTOR)
    pectoral_response_s: float = _param(
        0.12, "fin", "s",
        "Time constant of the pectoral fins following the module",
        source="an animator's choice; no measured source", minimum=0.0,
        exclusive_minimum=True, maximum=2.0)
    pectoral_scull_speed_body_lengths_per_s: float = _param(
        1.0, "fin", "L/s",
        "Below this speed the pectoral fins scull, alternately",
        source="bluegill labriform swimming at 0.3-1.0 L/s (J. Exp. Biol. "
        "210:4265)", minimum=0.0)
    pectoral_scull_hz: float = _param(
        1.5, "fin", "Hz", "Beat frequency of the pectoral fins when sculling",
        source="bluegill pectoral beats at 1.2-2.1 Hz (J. Exp. Biol. 210:4265)",
        minimum=0.0, exclusive_minimum=True, maximum=10.0)
    pectoral_scull_amplitude_rad: float = _param(
        0.4, "fin", "rad", "Amplitude of the pectoral fins' sculling beat",
        source="an estimate; no measured source", minimum=0.0,
        maximum=math.pi / 2)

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

    def scaled_to_length(self, body_length_m: float) -> "FishParameters":
        """The same fish at another size, swimming alike in body lengths.

        With s the ratio of the lengths: mass s^3, wetted area s^2, force
        s^4 (so F/m, the kick's acceleration, grows as s: the same in body
        lengths per s^2) and rotation radius sqrt(s). Speeds, ranges and
        distances are already in body lengths; the drag rates (1/tau0 and
        e u with e = C_D rho S / 2m) are then the same, and so is every turn
        rate: eq. 9 has no lever arm, so its I = m r^2 grows as s^4 where a
        body's inertia grows as s^5 against a torque with a lever arm s.
        A fin coefficient K_F set by hand (rad/m) scales as 1/s.
        """
        if not (isinstance(body_length_m, (int, float)) and math.isfinite(body_length_m)
                and body_length_m > 0):
            raise ParameterError(
                f"body_length_m: must be greater than 0 m, got {body_length_m!r}")
        ratio = body_length_m / self.body_length_m
        changes = {"body_length_m": body_length_m, "mass_kg": self.mass_kg * ratio ** 3,
                   "reference_area_m2": self.reference_area_m2 * ratio ** 2,
                   "force_n": self.force_n * ratio ** 4,
                   "rotation_radius_m": self.rotation_radius_m * math.sqrt(ratio)}
        if self.fin_phase_coefficient_rad_per_m is not None:
            changes["fin_phase_coefficient_rad_per_m"] = (
                self.fin_phase_coefficient_rad_per_m / ratio)
        return self.replace(**changes)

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
        """Every parameter by name; matrices and vectors as (nested) lists."""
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


def field_kind(name: str) -> str:
    """SCALAR, MODULE_VECTOR, DISTRIBUTION or MATRIX."""
    return _KIND[name]


def matrix_field_names() -> tuple[str, ...]:
    """Names of the 4x4 transition-matrix parameters."""
    return tuple(name for name, kind in _KIND.items() if kind == MATRIX)


def vector_field_names() -> tuple[str, ...]:
    """Names of the parameters holding one value per module: the initial
    distribution and the per-module vectors."""
    return tuple(name for name, kind in _KIND.items()
                 if kind in (MODULE_VECTOR, DISTRIBUTION))


def from_dict(values: dict[str, Any], base: FishParameters | None = None
              ) -> FishParameters:
    """Parameters from a name -> value mapping over ``base`` (default values)."""
    return (base or FishParameters()).replace(**values)


class ParameterArrays:
    """The parameters of N fish stacked for vectorised use.

    Every scalar field becomes an (N,) float array of the same name (an
    optional field left empty is NaN), every per-module vector and the
    initial distribution an (N, 4) array, and the two transition matrices
    one (N, 2, 4, 4) array ``transitions`` (free, target).
    """

    def __init__(self, fish: Sequence[FishParameters]):
        self.count = len(fish)
        for spec in parameter_fields():
            name = spec.name
            kind = spec.metadata["kind"]
            if kind == MATRIX:
                continue
            values = [getattr(p, name) for p in fish]
            if kind == SCALAR:
                values = [math.nan if v is None else v for v in values]
            setattr(self, name, np.array(values, dtype=float))
        self.transitions = np.array(
            [[p.free_transition, p.target_transition] for p in fish], float)
        self.max_speed_m_s = self.max_speed_body_lengths_per_s * self.body_length_m
        self.fin_phase_rate_rad_per_m = np.array(
            [p.fin_phase_rate_rad_per_m for p in fish])


def _to_plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_to_plain(item) for item in value]
    return value


def _canonical(name: str, value: Any) -> Any:
    """Matrices and vectors as tuples of floats; scalars as float (or None)."""
    kind = _KIND[name]
    if kind == MATRIX:
        try:
            return tuple(tuple(float(x) for x in row) for row in value)
        except (TypeError, ValueError) as error:
            raise ParameterError(
                f"{name}: must be a 4x4 matrix of numbers ({error})") from None
    if kind in (MODULE_VECTOR, DISTRIBUTION):
        try:
            return tuple(float(x) for x in value)
        except (TypeError, ValueError) as error:
            raise ParameterError(
                f"{name}: must be a list of {MODULE_COUNT} numbers, one per "
                f"module ({error})") from None
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(
            f"{name}: must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def _validate_field(spec: dataclasses.Field, value: Any) -> None:
    name = spec.name
    meta = spec.metadata
    kind = meta["kind"]
    if kind == MATRIX:
        validate_transition_matrix(value, name)
        return
    if kind == DISTRIBUTION:
        validate_distribution(value, name)
        return
    if kind == MODULE_VECTOR:
        array = _as_float_array(value, name)
        if array.shape != (MODULE_COUNT,):
            raise ParameterError(
                f"{name}: must have {MODULE_COUNT} entries, one per module, "
                f"got shape {array.shape}")
        for index, item in enumerate(array):
            _validate_number(f"{name}: entry {index} ({MODULE_NAMES[index]})",
                             float(item), meta)
        return
    if value is None:
        if meta["optional"]:
            return
        raise ParameterError(f"{name}: a value is required")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(
            f"{name}: must be a number, got {type(value).__name__} {value!r}")
    _validate_number(name, value, meta)


def _validate_number(label: str, value: float, meta: dict[str, Any]) -> None:
    """Check one number against a field's range; ``label`` starts the message."""
    if not math.isfinite(value):
        raise ParameterError(f"{label}: must be finite, got {value}")
    low, high = meta["minimum"], meta["maximum"]
    if low is not None:
        if meta["exclusive_minimum"] and value <= low:
            raise ParameterError(
                f"{label}: must be greater than {low:g} {meta['unit']}, "
                f"got {value:g}")
        if value < low:
            raise ParameterError(
                f"{label}: must be at least {low:g} {meta['unit']}, "
                f"got {value:g}")
    if high is not None and value > high:
        raise ParameterError(
            f"{label}: must be at most {high:g} {meta['unit']}, got {value:g}")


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


_KIND = {spec.name: spec.metadata["kind"] for spec in parameter_fields()}
