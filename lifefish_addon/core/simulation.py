"""The simulation loop: the five-layer fish of section 4, vectorised over fish.

Every ``CONTROL_INTERVAL_S`` the fish's nervous system ticks, layer by layer:

1. the input layer perceives the glass and the food (:mod:`perception`);
2. the sensory storage keeps what was seen as a target (:mod:`memory`);
3. motion generation picks the module whose time is up, or that a new
   stimulus interrupts, and draws its parameters; a kick fixes its aim
   (:mod:`decision`);
4. the actuator moves the body through the tick in closed form with the
   commanded force held (:mod:`locomotion`); the glass holds what would
   pass it (:mod:`water`);
5. the output layer gives the pose and the caudal fin (:mod:`output`).

Output samples are evaluated from each tick's closed-form motion at their
own times, so the frame rate changes only where the motion is sampled (and
the fastest tail beat shown), never the motion.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from . import decision, guides, locomotion, output, perception, random_streams, social
from .memory import FOOD_TARGET, SensoryMemory
from .motion_modules import (ACCELERATION, CRUISE, FREE_SWIMMING, NATURAL_SLOWDOWN,
                             SLOWDOWN, TARGET_SWIMMING)
from .parameters import FishParameters, ParameterArrays, ParameterError
from .tank import Aquarium, Tank, validate_food
from .trajectory import Trajectory
from .water import Water

CONTROL_INTERVAL_S = 0.05
"""Tick of the fish's nervous system, 20 times a second: perception, memory,
module selection and the commanded force. Module durations are rounded to it."""
_FLUSH_SAMPLES = 40
"""Output samples evaluated together (more when one tick holds more)."""
_SAMPLE_EPSILON_S = 1e-9
_START_ATTEMPTS = 64
"""Random starts a fish tries before its water counts as too small."""
CATCH_UP_LIMIT = 2.0
"""A fish behind its guide swims at most this many times harder."""


class _Fish:
    """Per-fish constants derived once from the stacked parameters."""

    def __init__(self, fish: Sequence[FishParameters]):
        p = ParameterArrays(fish)
        self.p = p
        length = p.body_length_m
        self.cos_half_fov = np.cos(0.5 * p.field_of_view_rad)
        self.wall_range_m = p.wall_perception_body_lengths * length
        self.wall_interaction_m = p.wall_interaction_body_lengths * length
        self.food_range_m = p.food_perception_body_lengths * length
        self.eat_distance_m = p.eat_distance_body_lengths * length
        # Drag of each module (rows: fish, columns: Table 1), from the linear
        # rate b = 1 / tau0 and the quadratic e of eq. 12 times the module's
        # gain: the beating body in a kick, the straight body in natural
        # slowdown and cruise, B_v in voluntary slowdown (eq. 15).
        gain = np.column_stack((p.kick_drag_gain, np.ones(p.count), np.ones(p.count),
                                p.slowdown_translational_gain))
        quadratic = locomotion.quadratic_drag_per_m(
            p.drag_coefficient, p.water_density_kg_m3, p.reference_area_m2, p.mass_kg)
        self.linear_drag_per_s = gain / p.glide_time_constant_s[:, None]
        self.inverse_quadratic_drag_m = locomotion.inverse_quadratic_drag(
            gain * quadratic[:, None])
        # A kick's thrust at most drives to the maximum speed (4.1).
        self.kick_thrust_limit = locomotion.thrust_limit(
            p.max_speed_m_s, self.linear_drag_per_s[:, ACCELERATION],
            1.0 / self.inverse_quadratic_drag_m[:, ACCELERATION])
        # Rotational drag rate of each module: B_omega in slowdown (eq. 16).
        rate = p.rotational_drag_rate_per_s
        self.turn_damping = np.column_stack((rate, rate, rate,
                                             rate * p.slowdown_rotational_gain))
        self.initial_cumulative = decision.cumulative_rows(p.initial_distribution)
        self.transition_cumulative = decision.cumulative_rows(p.transitions)
        # Deflection ranges of eqs. 3-4 by swimming mode (columns: free, target).
        self.theta_range = np.column_stack((p.theta_deflection_rad,
                                            p.target_theta_deflection_rad))
        self.phi_range = np.column_stack((p.phi_deflection_rad,
                                          p.target_phi_deflection_rad))
        self.steering_gain = np.array((p.steering_gain, p.posture_gain))
        self.module_duration_ticks = p.module_duration_s / CONTROL_INTERVAL_S
        self.inverse_mass = 1.0 / p.mass_kg
        self.turning_radius_s = 1.0 / p.max_angular_speed_rad_s
        self.inverse_inertia = 1.0 / (p.mass_kg * p.rotation_radius_m ** 2)   # I = m r^2
        self.snout_m = 0.5 * length
        self.rows = np.arange(p.count)
        self.personal_space_m = p.personal_space_body_lengths * length
        self.neighbour_range_m = p.neighbour_range_body_lengths * length
        self.preferred_distance_m = p.social_distance_body_lengths * length
        self.attraction_range_m = p.attraction_range_body_lengths * length
        self.alignment_range_m = p.alignment_range_body_lengths * length
        self.neighbour_count = np.rint(p.social_neighbours).astype(np.int64)
        self.social = bool(np.any((p.social_attraction_rad > 0.0)
                                  | (p.social_alignment_rad > 0.0)
                                  | (p.social_speed_gain > 0.0)))
        """Whether any fish takes a heading change from its neighbours."""
        self.avoiding = bool(np.any(self.personal_space_m > 0.0))
        """Whether any fish keeps its body off the others."""


class Simulation:
    """A chunked simulation run; :func:`simulate` runs one to the end.

    Arguments are those of :func:`simulate`. Call :meth:`advance` until
    :attr:`done`, then :meth:`result`.
    """

    def __init__(self, fish: Sequence[FishParameters], seeds: Sequence[int],
                 tank: Tank | Aquarium, duration_s: float, fps: float, *,
                 food_positions_m: np.ndarray | None = None,
                 initial_position_m: np.ndarray | None = None,
                 initial_yaw_rad: np.ndarray | None = None,
                 initial_pitch_rad: np.ndarray | None = None,
                 initial_speed_m_s: np.ndarray | None = None,
                 kinds: Sequence[int] | None = None,
                 guide_list: Sequence[guides.Guide] = (),
                 guide_of_fish: Sequence[int] | None = None,
                 path_list: Sequence[guides.Path] = (),
                 path_of_fish: Sequence[int] | None = None,
                 preroll_s: float = 0.0, seed: int = 0):
        fish = list(fish)
        aquarium = tank if isinstance(tank, Aquarium) else Aquarium(tank=tank)
        _validate_run(fish, seeds, aquarium, duration_s, fps)
        self._kind = np.zeros(len(fish), dtype=np.int64) if kinds is None else np.array(
            [int(kind) for kind in kinds], dtype=np.int64)
        if self._kind.shape != (len(fish),):
            raise ParameterError(f"kinds: need one per fish ({len(fish)}), got "
                                 f"{self._kind.size}")
        self._food = validate_food(
            np.zeros((0, 3)) if food_positions_m is None else food_positions_m, aquarium)
        count = len(fish)
        self._fish = _Fish(fish)
        p = self._fish.p
        self._aquarium = aquarium
        self._tank = aquarium.tank
        self._tick_s = CONTROL_INTERVAL_S
        self._fps = float(fps)
        self._seed = int(seed)
        self._fish_seed = np.array([int(s) & 0xFFFFFFFFFFFFFFFF for s in seeds],
                                   dtype=np.uint64)
        self._keys = random_streams.stream_keys(self._fish_seed)
        self._directing = _Directing(self._keys, self._fish.p, guide_list, guide_of_fish,
                                     path_list, path_of_fish)
        if not (isinstance(preroll_s, (int, float)) and math.isfinite(preroll_s)
                and preroll_s >= 0):
            raise ParameterError(f"preroll_s: the run-up must be 0 or more seconds, "
                                 f"got {preroll_s!r}")
        self._water = Water(aquarium, p.body_length_m)
        if np.any(self._water.room_m() <= 0.0):
            raise ParameterError(
                "tank: smaller than the fish; every side must be longer than "
                "one body length")
        self._depth_band = self._preferred_depth_band()
        attitude = np.array((
            self._initial_values(
                initial_yaw_rad, count, "initial_yaw_rad",
                lambda: (2.0 * random_streams.uniform(
                    self._keys, 0, random_streams.INITIAL_YAW) - 1.0) * math.pi),
            np.clip(self._initial_values(initial_pitch_rad, count, "initial_pitch_rad",
                                         lambda: np.zeros(count)),
                    -p.max_pitch_rad, p.max_pitch_rad)))
        self._body = locomotion.BodyState(
            position=np.ascontiguousarray(self._initial_positions(
                initial_position_m, count).T),
            forward=locomotion.heading(attitude), attitude=attitude,
            turn_rate=np.zeros((2, count)),
            speed=np.clip(self._initial_values(
                initial_speed_m_s, count, "initial_speed_m_s",
                lambda: np.zeros(count)), 0.0, p.max_speed_m_s))
        self._memory = SensoryMemory(count)
        self._draws = decision.DecisionDraws(self._keys)
        self._module = np.full(count, -1, dtype=np.int64)
        self._mode = np.full(count, FREE_SWIMMING, dtype=np.int64)
        self._ticks_left = np.zeros(count, dtype=np.int64)
        """Ticks until the running module ends (it ends when this reaches 0)."""
        self._decision_count = np.zeros(count, dtype=np.int64)
        self._force_scale = np.ones(count)
        self._speed_scale = np.ones(count)
        """The neighbours' pull on a new module's force or speed."""
        self._cruise_speed = np.zeros(count)
        """m/s: the speed the running cruise holds."""
        self._aim_attitude = attitude.copy()
        """(2, N) yaw and pitch the current (or last) kick or slowdown aims at."""
        self._touched = np.zeros(count, dtype=bool)
        self._crowd: social.Crowding | None = None
        self._neighbours: social.NeighbourGrid | None = None
        self._fin_phase = np.zeros(count)
        self._tail_amplitude = np.zeros(count)
        self._food_available = np.ones(self._food.shape[0], dtype=bool)
        self._food_eaten_time = np.full(self._food.shape[0], np.nan)
        self._food_eaten_by = np.full(self._food.shape[0], -1, dtype=np.int64)
        self._constraint_hits = np.zeros(count, dtype=np.int64)
        self._decision_log: list[tuple[np.ndarray, ...]] = []
        self._tail_cap_hz = output.beat_frequency_cap_hz(self._fps)

        sample_count = int(round(duration_s * fps)) + 1
        self._sample_time = np.arange(sample_count) / self._fps
        tick = np.floor(self._sample_time / self._tick_s + _SAMPLE_EPSILON_S)
        self._sample_tick = tick.astype(np.int64)
        self._sample_offset = np.maximum(self._sample_time - tick * self._tick_s, 0.0)
        self._final_tick = int(self._sample_tick[-1])
        self._samples_before_tick = np.searchsorted(
            self._sample_tick, np.arange(self._final_tick + 2))
        """Index of the first output sample in each tick 0.. (and one past the end)."""
        self._next_sample = 0
        self._tick = -int(math.ceil(preroll_s / self._tick_s - 1e-9))
        """Ticks from the shot's first frame: negative during the run-up."""
        self._start = (self._body.position.copy(), self._body.attitude.copy(),
                       self._body.forward.copy())
        self._recorder = _SampleRecorder(
            self._fish, max(_FLUSH_SAMPLES, int(np.max(np.diff(self._samples_before_tick)))))
        # Output buffers are sample-major, (T, N) and (3 or 4, T, N), so a flush
        # writes one contiguous block per field; the trajectory gets (N, T)
        # and (N, T, 3 or 4) views of them. Modules and modes are small ints.
        self._out_position = np.empty((3, sample_count, count))
        self._out_quaternion = np.empty((4, sample_count, count))
        self._out_velocity = np.empty((3, sample_count, count))
        self._out_yaw_rate = np.empty((sample_count, count))
        self._out_pitch_rate = np.empty((sample_count, count))
        self._out_fin_phase = np.empty((sample_count, count))
        self._out_tail_amplitude = np.empty((sample_count, count))
        self._out_fin_angle = np.empty((sample_count, count))
        self._out_module = np.empty((sample_count, count), dtype=np.int8)
        self._out_mode = np.empty((sample_count, count), dtype=np.int8)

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
        if self._tick < 0:
            self._run_up()
        ticks = (self._final_tick + 1 if math.isinf(seconds)
                 else max(1, int(round(seconds / self._tick_s))))
        last = min(self._final_tick, self._tick + ticks - 1)
        while self._tick <= last:
            self._run_tick()
            if self._recorder.full:
                self._emit_samples()
        self._emit_samples()

    def result(self) -> Trajectory:
        """The sampled trajectory; runs whatever is left first."""
        self.advance(math.inf)
        log = self._decision_log
        return Trajectory(
            time=self._sample_time.copy(),
            position=self._out_position.T,
            quaternion=self._out_quaternion.T,
            velocity=self._out_velocity.T,
            yaw_rate=self._out_yaw_rate.T,
            pitch_rate=self._out_pitch_rate.T,
            fin_phase=self._out_fin_phase.T,
            tail_amplitude=self._out_tail_amplitude.T,
            fin_angle=self._out_fin_angle.T,
            module=self._out_module.T,
            swimming_mode=self._out_mode.T,
            body_length=self._fish.p.body_length_m.copy(),
            fish_seed=self._fish_seed.copy(),
            fps=self._fps, seed=self._seed, control_interval_s=self._tick_s,
            tank_center=np.asarray(self._tank.center_m, float),
            tank_size=np.asarray(self._tank.size_m, float),
            decision_fish=np.concatenate([entry[0] for entry in log]),
            decision_time=np.concatenate(
                [np.full(entry[0].size, entry[1]) for entry in log]),
            decision_from=np.concatenate([entry[2] for entry in log]),
            decision_to=np.concatenate([entry[3] for entry in log]),
            decision_mode=np.concatenate([entry[4] for entry in log]),
            food_position=self._food.copy(),
            food_eaten_time=self._food_eaten_time.copy(),
            food_eaten_by=self._food_eaten_by.copy(),
            constraint_hits=self._constraint_hits.copy(),
            body_width=self._fish.p.body_width_body_lengths * self._fish.p.body_length_m,
        )

    # --- set-up ----------------------------------------------------------------
    def _initial_positions(self, given: np.ndarray | None, count: int) -> np.ndarray:
        if given is None:
            return self._draw_positions(count)
        position = np.array(given, dtype=float)
        if position.shape != (count, 3):
            raise ParameterError(
                f"initial_position_m: need shape ({count}, 3), got {position.shape}")
        if not np.all(np.isfinite(position)):
            raise ParameterError("initial_position_m: must be finite")
        outside = np.flatnonzero(~self._aquarium.contains(position))
        if outside.size:
            index = int(outside[0])
            raise ParameterError(
                f"fish {index}: starts at "
                f"{tuple(round(float(v), 4) for v in position[index])} m, "
                f"outside the water")
        return np.ascontiguousarray(self._water.clamp(position.T).T)

    def _draw_positions(self, count: int) -> np.ndarray:
        """Random starts in the water, 1.5 body lengths (or a quarter of the
        tank) off the glass: the first of each fish's candidates (its own
        stream's draws) that lies in free water."""
        length = self._fish.p.body_length_m
        tank = self._tank
        inset = np.minimum(1.5 * length[:, None], 0.25 * np.asarray(tank.size_m, float))
        low = tank.minimum_m + inset
        span = (tank.maximum_m - inset) - low
        chosen = np.full((count, 3), np.nan)
        waiting = np.arange(count)
        for attempt in range(_START_ATTEMPTS):
            draws = random_streams.uniform_channels(
                self._keys[waiting], np.full(waiting.size, attempt),
                (random_streams.INITIAL_POSITION_X, random_streams.INITIAL_POSITION_Y,
                 random_streams.INITIAL_POSITION_Z))
            candidate = tank.to_world(low[waiting] + draws * span[waiting])
            free = self._aquarium.contains(candidate, 1.5 * length[waiting])
            chosen[waiting[free]] = candidate[free]
            waiting = waiting[~free]
            if not waiting.size:
                return chosen
        raise ParameterError(
            f"fish {int(waiting[0])}: found no free water {1.5 * length[waiting[0]]:.3g} m "
            f"from the glass and the obstacles to start in; the water is too small or "
            f"too crowded for this fish")

    def _preferred_depth_band(self):
        """(low, high, approach) (N,) m of the depth band each fish keeps to
        (NaN for a fish without a preferred depth), or None if none has one."""
        p = self._fish.p
        if np.all(np.isnan(p.preferred_depth_fraction)):
            return None
        low, high = self._water.height_range_m()
        height = high - low
        centre = low + p.preferred_depth_fraction * height
        half = 0.5 * p.depth_spread_fraction * height
        return centre - half, centre + half, p.depth_approach_body_lengths * p.body_length_m

    @staticmethod
    def _initial_values(given, count, name, default):
        """Per-fish initial values (N,), or ``default()`` when not given."""
        if given is None:
            return default()
        values = np.array(given, dtype=float).reshape(-1)
        if values.shape != (count,) or not np.all(np.isfinite(values)):
            raise ParameterError(f"{name}: need {count} finite values")
        return values

    def _run_up(self) -> None:
        """The run-up: the fish swim from their starts for the run-up's
        ticks, then are put back where the animator placed them, heading as
        they were, keeping what they were doing (speed, turn, module, memory,
        tail), so the shot's first frame finds them already swimming."""
        while self._tick < 0:
            self._run_tick()
        position, attitude, forward = self._start
        body = self._body
        turned = attitude[0] - body.yaw
        self._aim_attitude[0] += turned
        body.position, body.forward = position.copy(), forward.copy()
        body.attitude = attitude.copy()

    # --- one tick ----------------------------------------------------------------
    def _run_tick(self) -> None:
        """The five layers once (section 4), then the body through the tick."""
        fish, body = self._fish, self._body
        forward = body.forward
        walls = self._water.walls(body.position, forward)
        wall_view, food_seen = self._perceive(forward, walls)           # 4.1
        if fish.avoiding:
            self._crowd = social.crowding(body.position, forward, fish.personal_space_m,
                                           fish.cos_half_fov)
        self._neighbours = None
        stimulus = self._memory.store(                                   # 4.2
            wall_view.seen, food_seen, self._tick_s, fish.p.memory_s,
            fish.p.food_chase_s, fish.p.food_satiation_s)
        self._directing.update(self._tick * self._tick_s, body.position)
        self._mode = np.where(self._memory.has_target | self._directing.active,
                              TARGET_SWIMMING, FREE_SWIMMING)
        self._decide(stimulus | self._touched, wall_view, walls)         # 4.3
        motion, tail = self._actuate(forward)                            # 4.4, 4.5
        if self._tick >= 0:
            first, end = self._samples_before_tick[self._tick:self._tick + 2]
            if end > first:
                self._recorder.record(end - first, motion, tail, self._module, self._mode)
        self._tick += 1

    def _perceive(self, forward: np.ndarray, walls):
        fish, body = self._fish, self._body
        wall_view = perception.see_walls(
            walls, forward, body.speed, fish.wall_range_m, fish.cos_half_fov,
            fish.turning_radius_s, fish.p.wall_lookahead_s, self._tick_s)
        food_seen = None
        if self._food.shape[0]:
            food_seen = perception.nearest_visible_food(
                body.position, forward, self._food, self._food_available,
                fish.food_range_m, fish.cos_half_fov)
        return wall_view, food_seen

    def _decide(self, interrupted: np.ndarray, wall_view, walls) -> None:
        """Stage 1 and 2 for every fish whose module ends or is interrupted.

        A new stimulus, or the glass touched, ends the running module, and so
        does the glass ahead for a glide. A gliding fish that must brake for
        the glass brakes (slowdown), and so does any fish with a body too
        close ahead."""
        gliding = (self._module == NATURAL_SLOWDOWN) | (self._module == CRUISE)
        brake = wall_view.must_brake & gliding
        if self._crowd is not None:
            brake |= self._crowd.crowded & (self._module != SLOWDOWN)
        due = ((self._ticks_left <= 0) | interrupted | brake
               | (gliding & wall_view.glass_ahead))
        deciding = np.flatnonzero(due)
        if deciding.size:
            self._choose(deciding, brake[deciding], walls)
        self._ticks_left -= 1

    def _choose(self, deciding: np.ndarray, braking: np.ndarray, walls) -> None:
        fish = self._fish
        p = fish.p
        mode = self._mode[deciding]
        previous = self._module[deciding]
        # A fish's first module comes from the initial distribution (at the
        # run-up's first tick, or the shot's), every later one from its matrix.
        first = (self._decision_count[deciding] == 0)[:, None]
        rows = np.where(first, fish.initial_cumulative[deciding],
                        fish.transition_cumulative[deciding, mode, previous])
        module_draw, theta_draw, phi_draw, force_draw, duration_draw = \
            self._draws.take(deciding, self._decision_count[deciding]).T
        chosen = decision.select_next(rows, module_draw)
        if braking.any():
            chosen[braking] = SLOWDOWN
        self._ticks_left[deciding] = decision.module_ticks(
            fish.module_duration_ticks[deciding, chosen],
            p.module_duration_jitter[deciding, chosen], duration_draw)
        symmetric = random_streams.symmetric_from_uniform
        self._force_scale[deciding] = 1.0 + symmetric(force_draw, p.force_jitter[deciding])
        steering = chosen != NATURAL_SLOWDOWN
        if steering.any():
            steer = deciding[steering]
            steer_mode = mode[steering]
            yaw_deflection = symmetric(phi_draw[steering], fish.phi_range[steer, steer_mode])
            pitch_deflection = symmetric(theta_draw[steering],
                                         fish.theta_range[steer, steer_mode])
            swimming = chosen[steering] >= 0
            self._speed_scale[steer] = 1.0
            self._aim(steer, swimming, yaw_deflection, pitch_deflection, walls)
            is_kick = chosen[steering] == ACCELERATION
            self._force_scale[steer] *= self._speed_scale[steer]
            cruise = steer[chosen[steering] == CRUISE]
            self._cruise_speed[cruise] = np.minimum(
                self._body.speed[cruise] * self._speed_scale[cruise], p.max_speed_m_s[cruise])
            # A kick lasts long enough to make its turn: one tick more than
            # the turn takes at the maximum turn rate.
            kick = steer[is_kick]
            turn_ticks = np.abs(self._aim_attitude[0, kick] - self._body.yaw[kick]) / (
                p.max_angular_speed_rad_s[kick] * self._tick_s)
            self._ticks_left[kick] = np.maximum(self._ticks_left[kick],
                                                np.ceil(turn_ticks).astype(np.int64) + 1)
        if self._tick >= 0:
            self._decision_log.append((deciding, self._tick * self._tick_s, previous,
                                       chosen, mode))
        self._module[deciding] = chosen
        self._decision_count[deciding] += 1

    def _aim(self, kick: np.ndarray, swimming: np.ndarray, yaw_deflection: np.ndarray,
             pitch_deflection: np.ndarray, walls) -> None:
        """Fix the aim of the kicks, cruises and voluntary slowdowns starting
        now (eqs. 3-4 with walls, bodies, neighbours and food).

        The fish means to swim on, level (free swimming, walls) or towards
        its preferred depth band, or to the food it chases; the walls in view,
        and a body too close ahead, turn that away; a kick or a cruise
        (``swimming``) also turns with its most influential neighbours."""
        fish, body = self._fish, self._body
        p = fish.p
        yaw = body.yaw[kick]
        if self._depth_band is None:
            pitch = np.zeros(kick.size)
        else:
            low, high, approach = self._depth_band
            pitch = decision.depth_pitch(body.position[2, kick], low[kick], high[kick],
                                         approach[kick])
        to_food = self._memory.kind[kick] == FOOD_TARGET
        if self._food.shape[0] and to_food.any():
            chasing = kick[to_food]
            offset = self._food[self._memory.food[chasing]].T - body.position[:, chasing]
            yaw[to_food] = np.arctan2(offset[1], offset[0])
            pitch[to_food] = np.arctan2(offset[2], np.hypot(offset[0], offset[1]))
        directing = self._directing
        guided = directing.active[kick]
        if guided.any():
            yaw[guided], pitch[guided] = directing.blend(kick[guided], yaw[guided],
                                                          pitch[guided], body.position)
        direction = locomotion.heading(np.array((yaw, pitch)))
        turn_sign = np.where(yaw_deflection < 0.0, -1.0, 1.0)
        rotation, closeness = perception.wall_turn(
            direction, walls.of(kick), fish.wall_interaction_m[kick],
            fish.cos_half_fov[kick], p.wall_repulsion_rad[kick], turn_sign)
        if self._crowd is not None:
            away, _ = perception.wall_turn(
                direction, social.body_walls(self._crowd, kick),
                fish.personal_space_m[kick], fish.cos_half_fov[kick],
                p.wall_repulsion_rad[kick], turn_sign)
            rotation = rotation + away
        if fish.social and swimming.any():
            # The school counts for what the guide leaves over.
            share = 1.0 - directing.weight[kick[swimming]] * guided[swimming]
            social_yaw, social_pitch = self._follow_neighbours(
                kick[swimming], yaw[swimming], pitch[swimming])
            yaw[swimming] += share * (social_yaw - yaw[swimming])
            pitch[swimming] += share * (social_pitch - pitch[swimming])
        # Random turning is weaker near the glass (Calovi et al. 2018).
        yaw_deflection = yaw_deflection * (1.0 - p.wall_random_damping[kick] * closeness)
        aim_yaw, self._aim_attitude[1, kick] = decision.kick_aim(
            yaw, pitch, rotation, yaw_deflection, pitch_deflection, p.max_pitch_rad[kick])
        # The aim is taken on the turn nearest the current heading.
        self._aim_attitude[0, kick] = body.yaw[kick] + decision.wrap_angle(aim_yaw - body.yaw[kick])
        if guided.any():
            directed = kick[guided]
            self._speed_scale[directed] *= directing.catch_up(directed, body.position)

    def _follow_neighbours(self, kick: np.ndarray, yaw: np.ndarray,
                           pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The direction a kick means to take, turned by its neighbours
        (attraction and alignment, Calovi et al. 2018)."""
        fish, body = self._fish, self._body
        p = fish.p
        if self._neighbours is None:
            self._neighbours = social.NeighbourGrid(body.position,
                                                    float(np.max(fish.neighbour_range_m)))
        turn = social.social_turn(
            self._neighbours, kick, body.forward, self._kind, p.other_kind_weight,
            fish.cos_half_fov, fish.neighbour_range_m, fish.preferred_distance_m,
            fish.attraction_range_m, fish.alignment_range_m, p.social_attraction_rad,
            p.social_alignment_rad, fish.neighbour_count, p.social_speed_gain)
        self._speed_scale[kick] = turn.speed_scale
        return yaw + turn.yaw_rad, pitch + turn.pitch_rad

    def _actuate(self, forward: np.ndarray):
        """The commanded force of the running module, and the body and fin
        through the tick with it held (eqs. 3-18)."""
        fish, body = self._fish, self._body
        p = fish.p
        module = self._module
        of_module = (fish.rows, module)
        kicking = module == ACCELERATION
        theta, phi = decision.steering_angles(
            self._aim_attitude, body.attitude, body.turn_rate, p.steering_lead_s,
            fish.steering_gain)
        right, up, ahead = locomotion.force_components(                  # eqs. 5-7
            p.force_n * self._force_scale, theta, phi)
        thrust, yaw_acceleration, pitch_acceleration = locomotion.accelerations(
            right, up, ahead, fish.inverse_mass, fish.inverse_inertia)   # eqs. 8-9
        linear = fish.linear_drag_per_s[of_module]
        inverse_quadratic = fish.inverse_quadratic_drag_m[of_module]
        thrust = np.where(kicking, np.minimum(thrust, fish.kick_thrust_limit), 0.0)
        cruising = module == CRUISE
        if cruising.any():
            thrust = np.where(cruising, locomotion.holding_thrust(
                self._cruise_speed, linear, 1.0 / inverse_quadratic), thrust)
        # A kick turns towards its aim, and so do cruise (the fish swims on,
        # steering as it goes) and voluntary slowdown (it brakes and turns);
        # natural slowdown, the glide, holds its course (Table 1).
        angular = np.array((yaw_acceleration, pitch_acceleration))
        angular *= module != NATURAL_SLOWDOWN
        motion = locomotion.segment(                                     # eqs. 10-16
            body, thrust, linear, inverse_quadratic, angular,
            fish.turn_damping[of_module], p.max_angular_speed_rad_s, p.max_pitch_rad)
        end = motion.at(self._tick_s)
        # The tail beats at the kick's terminal speed, else at the tick's mean.
        beat_speed = np.where(kicking, motion.terminal_speed, 0.5 * (body.speed + end.speed))
        # The beat stops with the kick: through its last tick the tail falls
        # towards the straight body of the glide that follows.
        amplitude = p.tail_amplitude[of_module]
        ending = kicking & (self._ticks_left <= 0)
        amplitude = np.where(ending, p.tail_amplitude[:, NATURAL_SLOWDOWN], amplitude)
        tail = output.tail_segment(
            self._fin_phase, self._tail_amplitude, beat_speed,
            p.fin_phase_rate_rad_per_m, amplitude, p.tail_rise_s, p.tail_fall_s,
            self._tail_cap_hz)
        self._fin_phase, self._tail_amplitude = tail.at(self._tick_s)
        self._eat(body.position, forward, end.position, end.forward)
        end.position, along_glass, kept, touched = self._water.hold(end.position,
                                                                    end.forward)
        self._touched = touched
        if touched.any():
            self._glance(end, along_glass, kept, touched)
        self._body = end
        return motion, tail

    def _glance(self, end, along_glass: np.ndarray, kept: np.ndarray,
                touched: np.ndarray) -> None:
        """Fish the glass held: the velocity into it is gone, and the heading
        turns towards the glass, as far as the turn-rate limit allows in a
        tick (4.1); the turn the fish was making stops."""
        self._constraint_hits += touched
        hit = np.flatnonzero(touched)
        limit = self._fish.p.max_angular_speed_rad_s[hit] * self._tick_s
        forward = locomotion.turn_towards(end.forward[:, hit], along_glass[:, hit], limit)
        end.forward[:, hit] = forward
        yaw = end.attitude[0, hit]
        end.attitude[0, hit] = yaw + decision.wrap_angle(
            np.arctan2(forward[1], forward[0]) - yaw)
        end.attitude[1, hit] = np.arcsin(np.clip(forward[2], -1.0, 1.0))
        end.turn_rate[:, hit] = 0.0
        end.speed = end.speed * kept

    def _eat(self, start: np.ndarray, start_forward: np.ndarray, end: np.ndarray,
             end_forward: np.ndarray) -> None:
        """Food the snouts passed during the tick is eaten and gone."""
        if not self._food.shape[0] or not self._food_available.any():
            return
        snout = self._fish.snout_m
        eater = perception.food_eaten(start + start_forward * snout,
                                      end + end_forward * snout, self._food,
                                      self._food_available, self._fish.eat_distance_m)
        eaten = np.flatnonzero(eater >= 0)
        if eaten.size:
            self._food_available[eaten] = False
            self._food_eaten_time[eaten] = (self._tick + 1) * self._tick_s
            self._food_eaten_by[eaten] = eater[eaten]
            self._memory.lose_eaten(eaten)
            self._memory.forget_food(np.unique(eater[eaten]),
                                     self._fish.p.food_satiation_s)

    # --- output -----------------------------------------------------------------
    def _emit_samples(self) -> None:
        """Evaluate the recorded output samples, the next ones in order."""
        recorder = self._recorder
        if not recorder.size:
            return
        start = self._next_sample
        stop = start + recorder.size
        offset = self._sample_offset[start:stop, None]
        motion, tail, module, mode = recorder.segments()
        state = motion.at(offset)                                          # (S, N)
        phase, amplitude = tail.at(offset)
        span = slice(start, stop)
        self._out_position[:, span] = self._water.clamp(state.position)
        self._out_quaternion[:, span] = output.yaw_pitch_quaternion(state.yaw, state.pitch)
        np.multiply(state.forward, state.speed, out=self._out_velocity[:, span])
        self._out_yaw_rate[span] = state.turn_rate[0]
        self._out_pitch_rate[span] = state.turn_rate[1]
        self._out_fin_phase[span] = phase
        self._out_tail_amplitude[span] = amplitude
        self._out_fin_angle[span] = output.fin_angle(self._fish.p.fin_max_angle_rad,
                                                     amplitude, phase)
        self._out_module[span] = module
        self._out_mode[span] = mode
        self._next_sample = stop
        recorder.clear()


class _Directing:
    """Each fish's guide or path this tick: where it aims, and how strongly."""

    def __init__(self, keys: np.ndarray, p: ParameterArrays, guide_list, guide_of_fish,
                 path_list, path_of_fish):
        count = keys.shape[0]
        self.guides = list(guide_list)
        self.paths = list(path_list)
        self.guide_of = _assignment(guide_of_fish, count, len(self.guides), "guide_of_fish")
        self.path_of = _assignment(path_of_fish, count, len(self.paths), "path_of_fish")
        both = np.flatnonzero((self.guide_of >= 0) & (self.path_of >= 0))
        if both.size:
            raise ParameterError(f"fish {int(both[0])}: has both a guide and a path; "
                                 f"give it one of them")
        for item in self.guides + self.paths:
            item.validate()
        length = p.body_length_m
        draws = random_streams.uniform_channels(
            keys, np.zeros(count), (random_streams.GUIDE_OFFSET_1,
                                    random_streams.GUIDE_OFFSET_2,
                                    random_streams.GUIDE_OFFSET_3))
        self.arrival_m = p.guide_arrival_body_lengths * length
        self.offset_m = guides.ball_offsets(*draws.T) * (p.guide_spread * self.arrival_m)
        self.lateral = guides.disk_offsets(draws[:, 0], draws[:, 1]) * p.path_spread
        self.lookahead_m = p.path_lookahead_body_lengths * length
        self.guide_weight = p.guide_weight
        self.speed_gain = p.guide_speed_gain
        self.lead_s = p.guide_lead_s
        self.target = np.zeros((3, count))
        self.weight = np.zeros(count)
        self.active = np.zeros(count, dtype=bool)
        self.any = bool(self.guides and np.any(self.guide_of >= 0)) or bool(
            self.paths and np.any(self.path_of >= 0))

    def update(self, time_s: float, position_m: np.ndarray) -> None:
        """Targets at ``time_s``: the guide's point, or the path ahead; a fish
        that has arrived, or has finished an open path, is not directed."""
        if not self.any:
            return
        self.active[:] = False
        for index, guide in enumerate(self.guides):
            fish = np.flatnonzero(self.guide_of == index)
            if not fish.size:
                continue
            _, influence = guide.at(time_s)
            self.target[:, fish] = (guide.positions_at(time_s + self.lead_s[fish])
                                    + self.offset_m[:, fish])
            self.weight[fish] = self.guide_weight[fish] * influence
            gap = self.target[:, fish] - position_m[:, fish]
            far = np.sqrt(np.sum(gap * gap, axis=0)) > self.arrival_m[fish]
            self.active[fish] = far & (influence > 0.0)
        for index, path in enumerate(self.paths):
            fish = np.flatnonzero(self.path_of == index)
            if not fish.size:
                continue
            point, finished = guides.target_on_path(
                path, position_m[:, fish], self.lookahead_m[fish],
                self.lateral[:, fish] * path.radius_m)
            self.target[:, fish] = point
            self.weight[fish] = self.guide_weight[fish]
            self.active[fish] = ~finished

    def catch_up(self, fish: np.ndarray, position_m: np.ndarray) -> np.ndarray:
        """(K,) the factor on the force and cruise speed of guided ``fish``:
        1 at the arrival radius, growing with the gap, at most 2; a path's
        fish, at its lookahead, keep their pace."""
        gap = self.target[:, fish] - position_m[:, fish]
        lag = np.sqrt(np.sum(gap * gap, axis=0)) / self.arrival_m[fish] - 1.0
        on_guide = self.guide_of[fish] >= 0
        factor = 1.0 + self.speed_gain[fish] * np.maximum(lag, 0.0) * on_guide
        return np.minimum(factor, CATCH_UP_LIMIT)

    def blend(self, fish: np.ndarray, yaw: np.ndarray, pitch: np.ndarray,
              position_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The direction (yaw, pitch) the fish means to take, turned towards
        its target by its weight: the unit vectors blended."""
        own = locomotion.heading(np.array((yaw, pitch)))
        gap = self.target[:, fish] - position_m[:, fish]
        towards = gap / np.maximum(np.sqrt(np.sum(gap * gap, axis=0)), 1e-300)
        weight = self.weight[fish]
        blended = weight * towards + (1.0 - weight) * own
        return (np.arctan2(blended[1], blended[0]),
                np.arctan2(blended[2], np.hypot(blended[0], blended[1])))


def _assignment(values, count: int, available: int, name: str) -> np.ndarray:
    """Per-fish indices into a list (-1: none), checked."""
    if values is None:
        return np.full(count, -1, dtype=np.int64)
    array = np.array([int(value) for value in values], dtype=np.int64)
    if array.shape != (count,):
        raise ParameterError(f"{name}: need one per fish ({count}), got {array.size}")
    wrong = np.flatnonzero((array < -1) | (array >= available))
    if wrong.size:
        raise ParameterError(f"{name}: fish {int(wrong[0])} names guide or path "
                             f"{int(array[wrong[0]])}, but there are {available}")
    return array


class _SampleRecorder:
    """The closed-form motion of the output samples since the last flush: one
    row per sample, holding the segment of the tick it falls in, so that the
    samples of many ticks are evaluated at once.

    Only what changes from tick to tick is kept; what follows from the fish
    and its module (drag, turn damping, the pitch limit, the tail's time
    constant) is looked up again when the samples are evaluated."""

    _MOTION = ("position", "forward", "attitude", "terminal_speed", "speed_ratio",
               "speed_rate", "turn_rate_end", "turn_rate_excess")
    _TAIL = ("phase", "phase_rate", "amplitude_end", "amplitude_excess")

    def __init__(self, fish: _Fish, capacity: int):
        """``capacity``: rows kept before a flush; at least the most samples
        one tick holds."""
        count = fish.p.count
        self._fish = fish
        self._capacity = capacity
        leading = {"position": (3,), "forward": (3,), "attitude": (2,),
                   "turn_rate_end": (2,), "turn_rate_excess": (2,)}
        self._rows = {name: np.empty(leading.get(name, ()) + (capacity, count))
                      for name in self._MOTION + self._TAIL}
        self._module = np.empty((capacity, count), dtype=np.int64)
        self._mode = np.empty((capacity, count), dtype=np.int64)
        self._most_per_tick = 1
        self.size = 0

    @property
    def full(self) -> bool:
        """Whether the next tick's samples might not fit."""
        return self.size + self._most_per_tick > self._capacity

    def record(self, samples: int, motion, tail, module: np.ndarray,
               mode: np.ndarray) -> None:
        """The segment of a tick holding the next ``samples`` output samples."""
        self._most_per_tick = max(self._most_per_tick, samples)
        rows = slice(self.size, self.size + samples)
        for name in self._MOTION:
            self._rows[name][..., rows, :] = getattr(motion, name)[..., None, :]
        for name in self._TAIL:
            self._rows[name][rows] = getattr(tail, name)
        self._module[rows] = module
        self._mode[rows] = mode
        self.size += samples

    def segments(self):
        """The recorded samples' segments and fins (S, N), their modules and
        modes."""
        rows = slice(0, self.size)
        picked = {name: buffer[..., rows, :] for name, buffer in self._rows.items()}
        module = self._module[rows]
        fish = self._fish
        of_module = (fish.rows, module)
        linear = fish.linear_drag_per_s[of_module]
        inverse_drag = fish.inverse_quadratic_drag_m[of_module]
        ratio = picked["speed_ratio"]
        motion = locomotion.Segment(
            lower_root=-0.5 * (linear + picked["speed_rate"]) * inverse_drag,
            log_start=np.log1p(-ratio), inverse_drag=inverse_drag,
            turn_damping=fish.turn_damping[of_module],
            max_pitch=fish.p.max_pitch_rad,
            **{name: picked[name] for name in self._MOTION})
        excess = picked["amplitude_excess"]
        tail = output.TailSegment(
            amplitude_rate=np.where(excess < 0.0, 1.0 / fish.p.tail_rise_s,
                                    1.0 / fish.p.tail_fall_s),
            **{name: picked[name] for name in self._TAIL})
        return motion, tail, module, self._mode[rows]

    def clear(self) -> None:
        self.size = 0


def simulate(fish: Sequence[FishParameters], seeds: Sequence[int], tank: Tank,
             duration_s: float, fps: float, **options) -> Trajectory:
    """Simulate ``fish`` in ``tank`` and sample the motion at ``fps``.

    ``seeds`` gives each fish its own random stream. Keyword options:
    ``food_positions_m`` (M, 3), ``initial_position_m`` (N, 3),
    ``initial_yaw_rad``, ``initial_pitch_rad`` and ``initial_speed_m_s``
    (N,; default: random heading, level, at rest), ``kinds`` (N, ints: fish
    of one kind, a species, follow each other fully, see
    ``other_kind_weight``; default: all one kind; the bake gives the fish of
    one preset one kind), and ``seed`` (recorded in
    the result). Invalid input raises :class:`ParameterError` before
    anything is simulated.
    """
    return Simulation(fish, seeds, tank, duration_s, fps, **options).result()


def fish_interact(fish: Sequence[FishParameters], food_count: int) -> bool:
    """Whether one fish's motion can change another's in a run of ``fish``
    with ``food_count`` food particles: through the food (who eats which
    particle), or through their neighbours (social terms or personal space).
    When it is False, each fish swims as it would alone."""
    return any(social.interacts(p) for p in fish) or (food_count > 0 and len(fish) > 1)


def _validate_run(fish, seeds, aquarium, duration_s, fps) -> None:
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
    aquarium.validate()
    for name, value in (("duration_s", duration_s), ("fps", fps)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)
                and value > 0):
            raise ParameterError(f"{name}: must be a positive number, got {value!r}")

