"""The simulation loop: five-layer fish (section 4) in a tank, vectorised over fish.

The fish's nervous system ticks every ``CONTROL_INTERVAL_S``: the input layer
(perception of walls and food, balance), sensory storage (a target held for
``memory_s``) and motion generation (free or target-oriented swimming; stage 1
selects a module when its time is up, stage 2 draws its parameters, and the
force and torque of the module are set). The actuator applies them at every
internal step of fixed length ``time_step_s`` (the module's rigid-body update
with drag and the physical limits), and the output layer gives the pose and
caudal fin. Output is sampled at ``fps`` by interpolating between steps, so
the frame rate changes only the sampling, never the motion.

Positions are held component-major, (3, N), inside a step so that every
array operation runs along the fish.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import dynamics, markov, perception, random_streams
from .motion_modules import (ACCELERATION, CRUISE, FREE_SWIMMING, MODULE_COUNT,
                             NATURAL_SLOWDOWN, SLOWDOWN, TARGET_SWIMMING)
from .parameters import FishParameters, ParameterError
from .tank import Tank, validate_food
from .trajectory import Trajectory

DEFAULT_TIME_STEP_S = 1.0 / 120.0
"""Internal step: 5 steps a frame at 24 fps, 2 at 60 fps, 4 at 30 fps."""
CONTROL_INTERVAL_S = 0.05
"""Tick of the fish's nervous system, 20 times a second: perception, memory,
module selection and the commanded force. Module durations are rounded to it."""
_EPSILON_STEPS = 1e-9
_LARGEST_YAW_ERROR_RAD = 0.75 * math.pi
_DRAW_BLOCK = 32
_DECISION_CHANNELS = (random_streams.MODULE_CHOICE,
                      random_streams.THETA_DEFLECTION,
                      random_streams.PHI_DEFLECTION,
                      random_streams.FORCE_JITTER,
                      random_streams.DURATION_JITTER)

_NO_TARGET = 0
_WALL_TARGET = 1
_FOOD_TARGET = 2


class _FishArrays:
    """Per-fish parameters stacked into (N,) arrays, plus derived quantities."""

    def __init__(self, fish: Sequence[FishParameters]):
        scalar_names = [name for name in fish[0].to_dict()
                        if name not in ("free_transition", "target_transition",
                                        "initial_distribution",
                                        "fin_phase_coefficient_rad_per_m")]
        for name in scalar_names:
            setattr(self, name, np.array([getattr(p, name) for p in fish], float))
        transitions = np.array([[p.free_transition, p.target_transition]
                                for p in fish], float)            # (N, 2, 4, 4)
        self.transition_cumulative = markov.cumulative_rows(transitions)
        self.initial_cumulative = markov.cumulative_rows(
            np.array([p.initial_distribution for p in fish], float))
        self.max_speed_m_s = np.array([p.max_speed_m_s for p in fish])
        self.fin_phase_rate_rad_per_m = np.array(
            [p.fin_phase_rate_rad_per_m for p in fish])
        length = self.body_length_m
        # Deflection ranges of eqs. 3-4 by swimming mode (columns: free, target).
        self.theta_range = np.column_stack(
            (self.theta_deflection_rad, self.target_theta_deflection_rad))
        self.phi_range = np.column_stack(
            (self.phi_deflection_rad, self.target_phi_deflection_rad))
        self.cos_half_fov = np.cos(0.5 * self.field_of_view_rad)
        self.wall_range_m = self.wall_perception_body_lengths * length
        self.food_range_m = self.food_perception_body_lengths * length
        self.eat_distance_m = self.eat_distance_body_lengths * length
        self.wall_margin_m = 0.5 * length
        self.speed_drag_per_speed = dynamics.drag_rate_per_speed(
            self.drag_coefficient, self.water_density_kg_m3,
            self.reference_area_m2, self.mass_kg)
        # Rotational drag acts on the speed of the fin tip, omega r (eq. 14).
        self.turn_drag_per_turn_rate = self.rotation_radius_m * dynamics.drag_rate_per_speed(
            self.rotational_drag_coefficient, self.water_density_kg_m3,
            self.reference_area_m2, self.mass_kg)
        # Drag gains by module (rows: fish; columns: modules of Table 1):
        # translational drag acts in natural slowdown and, magnified by B_v,
        # in slowdown (eq. 15); rotational drag in every module but
        # acceleration, magnified by B_omega in slowdown (eq. 16).
        self.speed_drag_gain = np.zeros((len(fish), MODULE_COUNT))
        self.speed_drag_gain[:, NATURAL_SLOWDOWN] = 1.0
        self.speed_drag_gain[:, SLOWDOWN] = self.slowdown_translational_gain
        self.turn_drag_gain = np.zeros((len(fish), MODULE_COUNT))
        self.turn_drag_gain[:, NATURAL_SLOWDOWN] = 1.0
        self.turn_drag_gain[:, CRUISE] = 1.0
        self.turn_drag_gain[:, SLOWDOWN] = self.slowdown_rotational_gain


class Simulation:
    """A chunked simulation run; :func:`simulate` runs one to the end.

    Arguments are those of :func:`simulate`. Call :meth:`advance` until
    :attr:`done`, then :meth:`result`.
    """

    def __init__(self, fish: Sequence[FishParameters], seeds: Sequence[int],
                 tank: Tank, duration_s: float, fps: float, *,
                 food_positions_m: np.ndarray | None = None,
                 initial_position_m: np.ndarray | None = None,
                 initial_yaw_rad: np.ndarray | None = None,
                 initial_pitch_rad: np.ndarray | None = None,
                 initial_speed_m_s: np.ndarray | None = None,
                 time_step_s: float = DEFAULT_TIME_STEP_S, seed: int = 0):
        fish = list(fish)
        _validate_run(fish, seeds, tank, duration_s, fps, time_step_s)
        self._food = validate_food(
            np.zeros((0, 3)) if food_positions_m is None else food_positions_m,
            tank)
        count = len(fish)
        self._tank = tank
        self._params = _FishArrays(fish)
        self._dt = float(time_step_s)
        self._fps = float(fps)
        self._seed = int(seed)
        self._fish_seed = np.array([int(s) & 0xFFFFFFFFFFFFFFFF for s in seeds],
                                   dtype=np.uint64)
        self._keys = random_streams.stream_keys(self._fish_seed)
        self._tank_minimum = tank.minimum_m
        self._tank_maximum = tank.maximum_m
        self._tank_middle = np.asarray(tank.center_m, float)
        self._control_steps = max(1, round(CONTROL_INTERVAL_S / self._dt))
        self._control_interval_s = self._control_steps * self._dt

        margin = self._params.wall_margin_m
        # The space each fish's centre can take, (3, N).
        self._reachable_low = np.asarray(self._tank_minimum, float)[:, None] + margin
        self._reachable_high = np.asarray(self._tank_maximum, float)[:, None] - margin
        if np.any(2.0 * margin >= np.min(tank.size_m)):
            raise ParameterError(
                "tank: smaller than the fish; every side must be longer than "
                "one body length")
        self._position = np.ascontiguousarray(
            self._initial_positions(initial_position_m, count).T)   # (3, N)
        self._yaw = self._initial_values(
            initial_yaw_rad, count, "initial_yaw_rad",
            lambda: (2.0 * random_streams.uniform(
                self._keys, 0, random_streams.INITIAL_YAW) - 1.0) * math.pi)
        self._pitch = self._initial_values(
            initial_pitch_rad, count, "initial_pitch_rad",
            lambda: np.zeros(count))
        self._pitch = np.clip(self._pitch, -self._params.max_pitch_rad,
                              self._params.max_pitch_rad)
        self._speed = np.clip(self._initial_values(
            initial_speed_m_s, count, "initial_speed_m_s",
            lambda: np.zeros(count)), 0.0, self._params.max_speed_m_s)
        self._pitch_rate = np.zeros(count)
        self._yaw_rate = np.zeros(count)
        self._fin_phase = np.zeros(count)
        self._module = np.full(count, -1, dtype=np.int64)
        self._mode = np.full(count, FREE_SWIMMING, dtype=np.int64)
        self._time_to_decision = np.zeros(count)
        self._decision_count = np.zeros(count, dtype=np.int64)
        self._draw_table = np.zeros((count, _DRAW_BLOCK, len(_DECISION_CHANNELS)))
        self._draw_base = np.full(count, -_DRAW_BLOCK, dtype=np.int64)
        self._theta_random = np.zeros(count)
        self._phi_random = np.zeros(count)
        self._force_scale = np.ones(count)
        self._speed_drag_gain = np.zeros(count)
        self._turn_drag_gain = np.zeros(count)
        self._memory_left = np.zeros(count)
        self._target_kind = np.full(count, _NO_TARGET, dtype=np.int64)
        self._target_direction = np.zeros((3, count))
        self._target_food = np.full(count, perception.NO_TARGET, dtype=np.int64)
        self._food_available = np.ones(self._food.shape[0], dtype=bool)
        self._food_eaten_time = np.full(self._food.shape[0], np.nan)
        self._food_eaten_by = np.full(self._food.shape[0], -1, dtype=np.int64)
        self._constraint_hits = np.zeros(count, dtype=np.int64)
        self._decision_log: list[tuple[np.ndarray, ...]] = []

        sample_count = int(round(duration_s * fps)) + 1
        self._sample_time = np.arange(sample_count) / self._fps
        in_steps = np.arange(sample_count) / (self._fps * self._dt)
        self._sample_step = np.floor(in_steps + _EPSILON_STEPS).astype(np.int64)
        weight = in_steps - self._sample_step
        self._sample_weight = np.where(weight > _EPSILON_STEPS, weight, 0.0)
        last = sample_count - 1
        self._final_step = int(self._sample_step[last]
                               + (self._sample_weight[last] > 0))
        # Output buffers are time-major, (T, ...), so that a sample is one
        # contiguous write; result() gives them fish-major. Every sample is
        # written once, so they start empty (numpy backs large empty arrays
        # with huge pages, which first writes fault in far fewer times).
        self._out_position = np.empty((sample_count, 3, count))
        self._out_yaw = np.empty((sample_count, count))
        self._out_pitch = np.empty((sample_count, count))
        self._out_velocity = np.empty((sample_count, 3, count))
        self._out_fin_phase = np.empty((sample_count, count))
        self._out_module = np.empty((sample_count, count), dtype=np.int64)
        self._out_mode = np.empty((sample_count, count), dtype=np.int64)
        self._step = 0
        self._next_sample = 0
        self._previous_state: tuple[np.ndarray, ...] | None = None
        self._forward = np.zeros((3, count))
        self._update_heading()
        self._think()
        self._emit_samples()

    # --- public interface ---------------------------------------------------
    @property
    def done(self) -> bool:
        """True once every output sample has been produced."""
        return self._next_sample >= self._sample_time.shape[0]

    @property
    def progress(self) -> float:
        """Fraction of the output produced, 0 to 1."""
        return self._next_sample / self._sample_time.shape[0]

    def advance(self, seconds: float) -> None:
        """Simulate the next ``seconds`` of output time (or up to the end)."""
        steps = self._final_step if math.isinf(seconds) else max(
            1, int(round(seconds / self._dt)))
        target = min(self._final_step, self._step + steps)
        while self._step < target:
            self._advance_one_step()

    def result(self) -> Trajectory:
        """The sampled trajectory; runs whatever is left first."""
        self.advance(math.inf)
        yaw, pitch, fin_phase, module, mode = (
            np.ascontiguousarray(values.T) for values in (
                self._out_yaw, self._out_pitch, self._out_fin_phase,
                self._out_module, self._out_mode))
        log = self._decision_log
        return Trajectory(
            time=self._sample_time.copy(),
            position=np.ascontiguousarray(self._out_position.transpose(2, 0, 1)),
            quaternion=_yaw_pitch_quaternion(yaw, pitch),
            velocity=np.ascontiguousarray(self._out_velocity.transpose(2, 0, 1)),
            fin_phase=fin_phase,
            fin_angle=self._params.fin_max_angle_rad[:, None] * np.sin(fin_phase),  # eq. 18
            module=module,
            swimming_mode=mode,
            body_length=self._params.body_length_m.copy(),
            fish_seed=self._fish_seed.copy(),
            fps=self._fps, seed=self._seed, time_step_s=self._dt,
            tank_center=np.asarray(self._tank.center_m, float),
            tank_size=np.asarray(self._tank.size_m, float),
            decision_fish=np.concatenate([entry[0] for entry in log]),
            decision_time=np.concatenate(
                [np.full(entry[0].size, entry[1] * self._dt) for entry in log]),
            decision_from=np.concatenate([entry[2] for entry in log]),
            decision_to=np.concatenate([entry[3] for entry in log]),
            decision_mode=np.concatenate([entry[4] for entry in log]),
            food_position=self._food.copy(),
            food_eaten_time=self._food_eaten_time.copy(),
            food_eaten_by=self._food_eaten_by.copy(),
            constraint_hits=self._constraint_hits.copy(),
        )

    # --- set-up ----------------------------------------------------------------
    def _initial_positions(self, given: np.ndarray | None, count: int
                           ) -> np.ndarray:
        if given is None:
            inset = np.minimum(1.5 * self._params.body_length_m[:, None],
                               0.25 * np.asarray(self._tank.size_m, float))
            low = self._tank_minimum + inset
            span = (self._tank_maximum - inset) - low
            draws = random_streams.uniform_channels(
                self._keys, np.zeros(count), (random_streams.INITIAL_POSITION_X,
                                              random_streams.INITIAL_POSITION_Y,
                                              random_streams.INITIAL_POSITION_Z))
            return low + draws * span
        position = np.array(given, dtype=float)
        if position.shape != (count, 3):
            raise ParameterError(
                f"initial_position_m: need shape ({count}, 3), got "
                f"{position.shape}")
        if not np.all(np.isfinite(position)):
            raise ParameterError("initial_position_m: must be finite")
        outside = np.flatnonzero(~self._tank.contains(position))
        if outside.size:
            index = int(outside[0])
            raise ParameterError(
                f"fish {index}: starts at "
                f"{tuple(round(float(v), 4) for v in position[index])} m, "
                f"outside the tank")
        return position

    @staticmethod
    def _initial_values(given, count, name, default):
        """Per-fish initial values (N,), or ``default()`` when not given."""
        if given is None:
            return default()
        values = np.array(given, dtype=float).reshape(-1)
        if values.shape != (count,) or not np.all(np.isfinite(values)):
            raise ParameterError(f"{name}: need {count} finite values")
        return values

    # --- one step ---------------------------------------------------------------
    def _advance_one_step(self) -> None:
        if (self._next_sample < self._sample_time.shape[0]
                and self._sample_step[self._next_sample] == self._step
                and self._sample_weight[self._next_sample] > 0):
            self._previous_state = self._state_snapshot()
        self._move()
        self._step += 1
        if self._step % self._control_steps == 0:
            self._think()
        self._emit_samples()

    def _think(self) -> None:
        """One tick of the nervous system: input, sensory storage, motion generation."""
        tick = self._control_interval_s
        new_stimulus = self._perceive()
        self._memory_left -= tick
        has_target = self._memory_left > 0.0
        self._target_kind[~has_target] = _NO_TARGET
        self._mode = np.where(has_target, TARGET_SWIMMING, FREE_SWIMMING)
        # A new stimulus interrupts the running module (4.3).
        self._time_to_decision[new_stimulus] = 0.0
        # A module ends at the tick nearest to its drawn duration.
        deciding = np.flatnonzero(self._time_to_decision < 0.5 * tick)
        if deciding.size:
            self._decide(deciding)
        self._time_to_decision -= tick
        self._command()
        self._find_fish_near_glass()

    def _perceive(self) -> np.ndarray:
        """The input layer and sensory storage; returns which fish met a new stimulus."""
        p = self._params
        position, forward = self._position, self._forward
        if self._food.shape[0]:
            snout = position + forward * (0.5 * p.body_length_m)
            eater = perception.food_eaten(snout, self._food, self._food_available,
                                          p.eat_distance_m)
            eaten = np.flatnonzero(eater >= 0)
            if eaten.size:
                self._food_available[eaten] = False
                self._food_eaten_time[eaten] = self._step * self._dt
                self._food_eaten_by[eaten] = eater[eaten]
                lost = (self._target_kind == _FOOD_TARGET) & np.isin(
                    self._target_food, eaten)
                self._memory_left[lost] = 0.0
                self._target_kind[lost] = _NO_TARGET
        # Walls are seen where the fish's body would touch them.
        wall_seen, wall_direction = perception.wall_avoidance(
            position, forward, self._reachable_low,
            self._reachable_high, p.wall_range_m, p.cos_half_fov)
        food_seen = perception.nearest_visible_food(
            position, forward, self._food, self._food_available,
            p.food_range_m, p.cos_half_fov)
        sees_food = (food_seen >= 0) & ~wall_seen
        new_stimulus = (
            (wall_seen & (self._target_kind != _WALL_TARGET))
            | (sees_food & ((self._target_kind != _FOOD_TARGET)
                            | (self._target_food != food_seen))))
        # Sensory storage (4.2): walls take priority over food.
        refreshed = wall_seen | sees_food
        self._memory_left = np.where(refreshed,
                                     p.memory_s + self._control_interval_s,
                                     self._memory_left)
        self._target_kind = np.where(
            wall_seen, _WALL_TARGET,
            np.where(sees_food, _FOOD_TARGET, self._target_kind))
        self._target_direction = np.where(wall_seen, wall_direction,
                                          self._target_direction)
        self._target_food = np.where(sees_food, food_seen, self._target_food)
        return new_stimulus

    def _decide(self, deciding: np.ndarray) -> None:
        """Stage 1 (3.2) picks the next module; stage 2 (3.3) its parameters."""
        p = self._params
        mode = self._mode[deciding]
        previous = self._module[deciding]
        rows = p.transition_cumulative[deciding, mode, np.maximum(previous, 0)]
        first = previous < 0
        if first.any():
            rows[first] = p.initial_cumulative[deciding[first]]
        module_draw, theta_draw, phi_draw, force_draw, duration_draw = \
            self._decision_draws(deciding).T
        chosen = markov.select_next(rows, module_draw)
        symmetric = random_streams.symmetric_from_uniform
        self._theta_random[deciding] = symmetric(
            theta_draw, p.theta_range[deciding, mode])                    # eq. 3
        self._phi_random[deciding] = symmetric(
            phi_draw, p.phi_range[deciding, mode])                        # eq. 4
        self._force_scale[deciding] = 1.0 + symmetric(
            force_draw, p.force_jitter[deciding])
        self._time_to_decision[deciding] = p.decision_interval_s[deciding] * (
            1.0 + symmetric(duration_draw, p.decision_interval_jitter[deciding]))
        self._decision_log.append((deciding, self._step, previous, chosen, mode))
        self._module[deciding] = chosen
        self._decision_count[deciding] += 1
        # Drag gains of the chosen module: natural slowdown (eqs. 12-14),
        # cruise (rotation only, 3.3.3), voluntary slowdown (eqs. 15-16).
        self._speed_drag_gain[deciding] = p.speed_drag_gain[deciding, chosen]
        self._turn_drag_gain[deciding] = p.turn_drag_gain[deciding, chosen]

    def _decision_draws(self, deciding: np.ndarray) -> np.ndarray:
        """The (K, 5) uniform draws of each deciding fish's next decision.

        Draws are made ahead in blocks of decisions per fish; the values are
        those of :func:`random_streams.uniform_channels` for the fish's
        decision counter, so blocking changes nothing but speed.
        """
        counter = self._decision_count[deciding]
        offset = counter - self._draw_base[deciding]
        stale = offset >= _DRAW_BLOCK
        if stale.any():
            refill = deciding[stale]
            base = counter[stale]
            counters = (base[:, None] + np.arange(_DRAW_BLOCK)).reshape(-1)
            draws = random_streams.uniform_channels(
                np.repeat(self._keys[refill], _DRAW_BLOCK), counters,
                _DECISION_CHANNELS)
            self._draw_table[refill] = draws.reshape(refill.size, _DRAW_BLOCK, -1)
            self._draw_base[refill] = base
            offset[stale] = 0
        return self._draw_table[deciding, offset]

    def _command(self) -> None:
        """Motion generation (4.3): the force of eqs. 3-7 and its accelerations.

        The accelerations of eqs. 8-9 are held until the next tick; the
        actuator integrates them at every step (eqs. 10-11).
        """
        p = self._params
        cos_yaw, sin_yaw = self._cos_yaw, self._sin_yaw
        cos_pitch, sin_pitch = self._cos_pitch, self._forward[2]
        # Deflection angles of eqs. 3-4, with the posture-control bias (4.3)
        # and, when swimming to a target, the direction of the target in the
        # body frame.
        theta = dynamics.HALF_PI + self._theta_random + p.posture_gain * (
            self._pitch + p.steering_lead_s * self._pitch_rate)
        phi = dynamics.HALF_PI + self._phi_random
        targeted = self._mode == TARGET_SWIMMING
        if targeted.any():
            target_x, target_y, target_z = self._current_target_direction()
            horizontal = target_x * cos_yaw + target_y * sin_yaw
            ahead = cos_pitch * horizontal + sin_pitch * target_z
            aside = cos_yaw * target_y - sin_yaw * target_x
            above = cos_pitch * target_z - sin_pitch * horizontal
            yaw_error = np.arctan2(aside, ahead) - self._yaw_rate * p.steering_lead_s
            # A target (nearly) behind: turn towards the middle of the tank,
            # braking and turning at once, rather than only braking or
            # sweeping the head through the nearest wall.
            behind = np.abs(yaw_error) > _LARGEST_YAW_ERROR_RAD
            if behind.any():
                to_middle_x = self._tank_middle[0] - self._position[0]
                to_middle_y = self._tank_middle[1] - self._position[1]
                middle_aside = cos_yaw * to_middle_y - sin_yaw * to_middle_x
                turn_sign = np.where(middle_aside >= 0.0, 1.0, -1.0)
                yaw_error = np.where(behind, turn_sign * _LARGEST_YAW_ERROR_RAD,
                                     yaw_error)
            level_distance = np.sqrt(ahead * ahead + aside * aside)
            pitch_error = (np.arctan2(above, level_distance)
                           - self._pitch_rate * p.steering_lead_s)
            theta = np.where(targeted, theta - pitch_error, theta)
            phi = np.where(targeted, phi + yaw_error, phi)

        right_n, up_n, forward_n = dynamics.force_components(
            p.force_n * self._force_scale, theta, phi)
        forward_acc, pitch_acc, yaw_acc = dynamics.acceleration_from_force(
            right_n, up_n, forward_n, p.mass_kg, p.rotation_radius_m)
        dt = self._dt
        accelerating = self._module == ACCELERATION
        # While swimming to a target the fish keeps turning towards it in every
        # module; only the acceleration module adds thrust.
        turn_step = np.where(accelerating | targeted, dt, 0.0)
        self._speed_gain_per_step = np.where(accelerating, forward_acc * dt, 0.0)
        self._pitch_rate_gain_per_step = pitch_acc * turn_step
        self._yaw_rate_gain_per_step = yaw_acc * turn_step

    def _find_fish_near_glass(self) -> None:
        """The fish that could reach the glass before the next tick.

        At most ``max_speed * tick`` away from a bound of its reachable space:
        only these need the actuator's last-resort constraint.
        """
        reach = self._params.max_speed_m_s * (self._control_interval_s + self._dt) + 1e-9
        near = ((self._position - self._reachable_low <= reach)
                | (self._reachable_high - self._position <= reach))
        self._near_glass = np.flatnonzero(near[0] | near[1] | near[2])
        self._near_glass_low = self._reachable_low[:, self._near_glass]
        self._near_glass_high = self._reachable_high[:, self._near_glass]

    def _move(self) -> None:
        """The actuator layer (4.4): one rigid-body step of every fish."""
        p = self._params
        dt = self._dt
        speed = self._speed + self._speed_gain_per_step                    # eq. 10
        pitch_rate = self._pitch_rate + self._pitch_rate_gain_per_step     # eq. 11
        yaw_rate = self._yaw_rate + self._yaw_rate_gain_per_step           # eq. 11

        # Drag of the running module, D dt <= 1 (eqs. 13-16).
        translational = dynamics.drag_rate(
            p.speed_drag_per_speed, speed, p.drag_rate_at_rest_per_s)
        speed = speed * dynamics.kept_after_drag(translational * self._speed_drag_gain, dt)
        turn_rate = np.sqrt(pitch_rate * pitch_rate + yaw_rate * yaw_rate)
        rotational = dynamics.drag_rate(
            p.turn_drag_per_turn_rate, turn_rate, p.drag_rate_at_rest_per_s)
        turn_keep = dynamics.kept_after_drag(rotational * self._turn_drag_gain, dt)

        # Physical limits (4.1).
        speed = np.minimum(np.maximum(speed, 0.0), p.max_speed_m_s)
        # Scale the turn by the drag kept, and down to the maximum turn rate.
        turn_scale = np.minimum(turn_keep,
                                p.max_angular_speed_rad_s / np.maximum(turn_rate, 1e-12))
        pitch_rate = pitch_rate * turn_scale
        self._yaw_rate = yaw_rate * turn_scale
        pitch = self._pitch + pitch_rate * dt
        pitch_limited = np.abs(pitch) > p.max_pitch_rad
        if pitch_limited.any():
            pitch = np.minimum(np.maximum(pitch, -p.max_pitch_rad), p.max_pitch_rad)
            pitch_rate = np.where(pitch_limited, 0.0, pitch_rate)
        self._pitch_rate = pitch_rate

        # The step is taken along the heading it started with.
        distance = speed * dt
        position = self._position + self._forward * distance
        near = self._near_glass
        if near.size:
            # Last resort: the glass stops the motion into it; the fish slides.
            moved = position[:, near]
            held = np.minimum(np.maximum(moved, self._near_glass_low),
                              self._near_glass_high)
            stopped = np.any(held != moved, axis=0)
            if stopped.any():
                position[:, near] = held
                self._constraint_hits[near] += stopped
        self._position = position
        self._speed = speed
        self._fin_phase = self._fin_phase + p.fin_phase_rate_rad_per_m * distance  # eq. 17
        self._pitch = pitch
        self._yaw = self._yaw + self._yaw_rate * dt
        self._update_heading()

    def _update_heading(self) -> None:
        """The forward axis (3, N) of the current yaw and pitch, and their cosines."""
        self._cos_yaw = np.cos(self._yaw)
        self._sin_yaw = np.sin(self._yaw)
        self._cos_pitch = np.cos(self._pitch)
        np.multiply(self._cos_pitch, self._cos_yaw, out=self._forward[0])
        np.multiply(self._cos_pitch, self._sin_yaw, out=self._forward[1])
        np.sin(self._pitch, out=self._forward[2])

    def _current_target_direction(self) -> np.ndarray:
        """World unit vectors (3, N) to each fish's remembered target."""
        direction = self._target_direction
        to_food = self._target_kind == _FOOD_TARGET
        if to_food.any():
            offset = self._food[np.maximum(self._target_food, 0)].T - self._position
            norm = np.sqrt(np.einsum("kn,kn->n", offset, offset))
            direction = np.where(to_food, offset / np.maximum(norm, 1e-12), direction)
        return direction

    # --- output -----------------------------------------------------------------
    def _state_snapshot(self) -> tuple[np.ndarray, ...]:
        return (self._position.copy(), self._yaw.copy(), self._pitch.copy(),
                self._speed.copy(), self._fin_phase.copy())

    def _emit_samples(self) -> None:
        current = (self._position, self._yaw, self._pitch, self._speed,
                   self._fin_phase)
        total = self._sample_time.shape[0]
        while self._next_sample < total:
            k = self._next_sample
            step, weight = self._sample_step[k], self._sample_weight[k]
            if weight == 0.0 and step == self._step:
                position, yaw, pitch, speed, fin_phase = current
                forward = self._forward
            elif weight > 0.0 and step == self._step - 1:
                position, yaw, pitch, speed, fin_phase = (
                    before + weight * (after - before) for before, after
                    in zip(self._previous_state, current))
                forward = _forward_axis(yaw, pitch).T
            else:
                break
            self._out_position[k] = position
            self._out_yaw[k] = yaw
            self._out_pitch[k] = pitch
            np.multiply(forward, speed, out=self._out_velocity[k])
            self._out_fin_phase[k] = fin_phase
            self._out_module[k] = self._module
            self._out_mode[k] = self._mode
            self._next_sample += 1


def simulate(fish: Sequence[FishParameters], seeds: Sequence[int], tank: Tank,
             duration_s: float, fps: float, **options) -> Trajectory:
    """Simulate ``fish`` in ``tank`` and sample the motion at ``fps``.

    ``seeds`` gives each fish its own random stream. Keyword options:
    ``food_positions_m`` (M, 3), ``initial_position_m`` (N, 3),
    ``initial_yaw_rad``, ``initial_pitch_rad`` and ``initial_speed_m_s``
    (N,; default: random heading, level, at rest), ``time_step_s`` and
    ``seed`` (recorded in the result). Invalid input raises
    :class:`ParameterError` before anything is simulated.
    """
    return Simulation(fish, seeds, tank, duration_s, fps, **options).result()


def _validate_run(fish, seeds, tank, duration_s, fps, time_step_s) -> None:
    if not fish:
        raise ParameterError("no fish to simulate")
    if len(seeds) != len(fish):
        raise ParameterError(
            f"seeds: need one per fish ({len(fish)}), got {len(seeds)}")
    checked = set()     # a school often shares one parameter set: check it once
    for index, parameters in enumerate(fish):
        if not isinstance(parameters, FishParameters):
            raise ParameterError(f"fish {index}: not a FishParameters")
        if parameters in checked:
            continue
        try:
            parameters.validate()
        except ParameterError as error:
            raise ParameterError(f"fish {index}: {error}") from None
        checked.add(parameters)
    tank.validate()
    for name, value in (("duration_s", duration_s), ("fps", fps),
                        ("time_step_s", time_step_s)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)
                and value > 0):
            raise ParameterError(f"{name}: must be a positive number, got {value!r}")
    if time_step_s > 1.0 / fps:
        raise ParameterError(
            f"time_step_s: {time_step_s:g} s is longer than a frame "
            f"(1/{fps:g} s)")


def _forward_axis(yaw_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """World forward unit vectors (..., 3) of an upright fish (roll 0)."""
    cos_pitch = np.cos(pitch_rad)
    return np.stack([cos_pitch * np.cos(yaw_rad), cos_pitch * np.sin(yaw_rad),
                     np.sin(pitch_rad)], axis=-1)


def _yaw_pitch_quaternion(yaw_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a yaw about world Z after a nose-up pitch, roll 0.

    Yaw is never wrapped, so the quaternions are sign-continuous in time.
    """
    cos_half_yaw, sin_half_yaw = np.cos(0.5 * yaw_rad), np.sin(0.5 * yaw_rad)
    cos_half_pitch = np.cos(0.5 * pitch_rad)
    sin_half_pitch = -np.sin(0.5 * pitch_rad)   # nose-up = negative about +Y
    return np.stack([cos_half_yaw * cos_half_pitch,
                     -sin_half_yaw * sin_half_pitch,
                     cos_half_yaw * sin_half_pitch,
                     sin_half_yaw * cos_half_pitch], axis=-1)
