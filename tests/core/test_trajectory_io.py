"""Trajectory on a tiny hand-made run: the npz round trip, the errors a bad
file gets, and of_fish's renumbering of decisions and eaten food."""

import numpy as np
import pytest

from lifefish_addon.core.trajectory import Trajectory, TrajectoryFileError


def tiny(fish=3, samples=2, decision_fish=(0, 2, 1, 2), eaten_by=(2, 0, -1, 1)):
    """``fish`` fish, ``samples`` samples; each array holds its fish's index
    so a subset shows which rows it kept."""
    rows = np.arange(fish, dtype=float)
    per_sample = np.repeat(rows[:, None], samples, axis=1)
    decisions = np.asarray(decision_fish, dtype=np.int64)
    return Trajectory(
        time=np.arange(samples) / 25.0,
        position=np.repeat(per_sample[:, :, None], 3, axis=2),
        quaternion=np.tile([1.0, 0.0, 0.0, 0.0], (fish, samples, 1)),
        velocity=np.zeros((fish, samples, 3)),
        yaw_rate=per_sample.copy(), pitch_rate=per_sample.copy(),
        fin_phase=per_sample.copy(), tail_amplitude=per_sample.copy(),
        fin_angle=per_sample.copy(), module=per_sample.astype(np.int64),
        swimming_mode=np.zeros((fish, samples), dtype=np.int64),
        body_length=0.1 + rows, fish_seed=np.arange(fish, dtype=np.uint64),
        fps=25.0, seed=7, control_interval_s=0.04,
        tank_center=np.zeros(3), tank_size=np.ones(3),
        decision_fish=decisions, decision_time=0.5 * np.arange(decisions.size),
        decision_from=np.full(decisions.size, -1, dtype=np.int64),
        decision_to=decisions + 10, decision_mode=np.zeros(decisions.size, dtype=np.int64),
        food_position=np.zeros((len(eaten_by), 3)),
        food_eaten_time=np.arange(len(eaten_by), dtype=float),
        food_eaten_by=np.asarray(eaten_by, dtype=np.int64),
        constraint_hits=np.arange(fish, dtype=np.int64), body_width=0.02 + rows)


def test_a_saved_trajectory_loads_with_its_scalars_as_python_numbers(tmp_path):
    path = tmp_path / "run.npz"
    tiny().save_npz(path)
    loaded = Trajectory.load_npz(path)
    assert type(loaded.fps) is float and loaded.fps == 25.0
    assert type(loaded.seed) is int and loaded.seed == 7
    assert type(loaded.control_interval_s) is float and loaded.control_interval_s == 0.04
    np.testing.assert_array_equal(loaded.position, tiny().position)
    np.testing.assert_array_equal(loaded.food_eaten_by, [2, 0, -1, 1])


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(TrajectoryFileError, match=r"nothing\.npz: no such file"):
        Trajectory.load_npz(tmp_path / "nothing.npz")


def test_a_file_that_is_not_npz_is_named_unreadable(tmp_path):
    path = tmp_path / "garbage.npz"
    path.write_bytes(b"not a zip archive at all")
    with pytest.raises(TrajectoryFileError, match=r"garbage\.npz: not a readable npz file \("):
        Trajectory.load_npz(path)


def test_a_file_holding_pickled_objects_is_refused(tmp_path):
    """Loading never unpickles: an object array makes the file unreadable."""
    path = tmp_path / "objects.npz"
    arrays = {name: np.asarray(value) for name, value in vars(tiny()).items()}
    arrays["time"] = np.array([{"a": 1}, None], dtype=object)
    np.savez(path, **arrays)
    with pytest.raises(TrajectoryFileError, match="not a readable npz file"):
        Trajectory.load_npz(path)


def test_the_fields_a_file_lacks_are_listed(tmp_path):
    path = tmp_path / "partial.npz"
    arrays = {name: np.asarray(value) for name, value in vars(tiny()).items()
              if name not in ("time", "position")}
    np.savez(path, **arrays)
    with pytest.raises(TrajectoryFileError,
                       match=r"partial\.npz: not a LifeFish trajectory, missing time, position$"):
        Trajectory.load_npz(path)


def test_a_file_without_the_optional_body_width_loads_with_its_default(tmp_path):
    path = tmp_path / "old.npz"
    arrays = {name: np.asarray(value) for name, value in vars(tiny()).items()
              if name != "body_width"}
    np.savez(path, **arrays)
    assert Trajectory.load_npz(path).body_width.shape == (0,)


def test_of_fish_renumbers_the_decisions_and_the_food_of_the_fish_kept():
    """Fish 2 and 0 kept (as 0 and 1): particle 0 (eaten by 2) is now fish 0's,
    particle 1 (by 0) fish 1's, particle 3 (by the fish left out) nobody's."""
    part = tiny().of_fish([2, 0])
    np.testing.assert_array_equal(part.body_length, [2.1, 0.1])
    np.testing.assert_array_equal(part.decision_fish, [1, 0, 0])
    np.testing.assert_array_equal(part.decision_to, [10, 12, 12])
    np.testing.assert_array_equal(part.food_eaten_by, [0, 1, -1, -1])
    assert part.food_eaten_by.dtype.kind == "i"


def test_of_no_fish_is_an_empty_run():
    part = tiny().of_fish([])
    assert part.fish_count == 0 and part.position.shape == (0, 2, 3)
    assert part.decision_fish.size == 0
    np.testing.assert_array_equal(part.food_eaten_by, [-1, -1, -1, -1])


def test_of_fish_takes_a_run_without_decisions():
    run = tiny(decision_fish=())
    part = run.of_fish([1])
    assert part.decision_fish.size == part.decision_time.size == 0
    np.testing.assert_array_equal(part.position, run.position[[1]])
    np.testing.assert_array_equal(part.food_eaten_by, [-1, -1, -1, 0])
