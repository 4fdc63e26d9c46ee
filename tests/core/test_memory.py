"""Sensory storage (4.2): targets held for a while, walls before food, and a
bounded interest in food."""

import numpy as np

from lifefish_addon.core.memory import FOOD_TARGET, NO_TARGET, WALL_TARGET, SensoryMemory
from lifefish_addon.core.perception import NO_FOOD

TICK = 0.05
ONE = np.ones(1)


def store(memory, wall=False, food=NO_FOOD, memory_s=0.2, chase_s=1.0, satiation_s=2.0):
    return memory.store(np.array([wall]), np.array([food]), TICK, ONE * memory_s,
                        ONE * chase_s, ONE * satiation_s)[0]


def test_a_seen_wall_is_a_new_stimulus_once_then_held_for_the_memory_time():
    memory = SensoryMemory(1)
    assert store(memory, wall=True)
    assert memory.kind[0] == WALL_TARGET and memory.has_target[0]
    assert not store(memory, wall=True)             # held: not new
    for _ in range(3):                              # 0.2 s of memory, then forgotten
        store(memory)
        assert memory.has_target[0]
    store(memory)
    assert memory.kind[0] == NO_TARGET and not memory.has_target[0]


def test_the_wall_takes_priority_over_food():
    memory = SensoryMemory(1)
    store(memory, wall=True, food=3)
    assert memory.kind[0] == WALL_TARGET


def test_a_new_food_particle_is_a_new_stimulus():
    memory = SensoryMemory(1)
    assert store(memory, food=3)
    assert memory.kind[0] == FOOD_TARGET and memory.food[0] == 3
    assert not store(memory, food=3)
    assert store(memory, food=5) and memory.food[0] == 5


def test_without_food_in_the_run_only_walls_matter():
    memory = SensoryMemory(2)
    new = memory.store(np.array([True, False]), None, TICK, np.full(2, 0.2),
                       np.ones(2), np.ones(2))
    assert list(new) == [True, False]
    assert list(memory.kind) == [WALL_TARGET, NO_TARGET]


def test_a_fish_gives_up_a_long_chase_and_then_ignores_food():
    memory = SensoryMemory(1)
    store(memory, food=1, chase_s=0.2, satiation_s=0.3)
    chased = 1
    while memory.kind[0] == FOOD_TARGET:
        store(memory, food=1, chase_s=0.2, satiation_s=0.3)
        chased += 1
    assert chased == 5                                   # 0.2 s of chasing
    ignored = 0
    while not store(memory, food=1, chase_s=0.2, satiation_s=0.3):
        ignored += 1
    assert ignored == 5                                  # 0.3 s of disinterest


def test_eaten_food_is_lost_and_the_eater_is_satiated():
    memory = SensoryMemory(2)
    memory.store(np.zeros(2, bool), np.array([4, 4]), TICK, np.full(2, 1.0), np.ones(2),
                 np.ones(2))
    memory.lose_eaten(np.array([4]))
    memory.forget_food(np.array([0]), np.full(2, 0.5))
    assert list(memory.kind) == [NO_TARGET, NO_TARGET]
    assert memory.food_ignored_s[0] == 0.5 and memory.food_ignored_s[1] == 0.0
    # The eater ignores food; the other fish sees a particle again at once.
    new = memory.store(np.zeros(2, bool), np.array([2, 2]), TICK, np.full(2, 1.0),
                       np.ones(2), np.ones(2))
    assert list(new) == [False, True]


def test_a_new_memory_holds_no_target_and_ignores_no_food():
    memory = SensoryMemory(3)
    np.testing.assert_array_equal(memory.has_target, [False, False, False])
    np.testing.assert_array_equal(memory.food, [NO_FOOD] * 3)
    for timer in (memory.time_left_s, memory.chase_left_s, memory.food_ignored_s):
        np.testing.assert_array_equal(timer, np.zeros(3))
    # So food seen on the first tick is a new stimulus and becomes the target.
    new = memory.store(np.zeros(3, bool), np.array([2, NO_FOOD, 0]), TICK, np.full(3, 0.2),
                       np.ones(3), np.full(3, 2.0))
    np.testing.assert_array_equal(new, [True, False, True])
    np.testing.assert_array_equal(memory.kind, [FOOD_TARGET, NO_TARGET, FOOD_TARGET])
    np.testing.assert_array_equal(memory.food[[0, 2]], [2, 0])


def test_without_food_a_wall_is_held_for_the_memory_time_by_its_fish_only():
    """The no-food path: only the fish that saw the wall holds it, for
    memory_s, counted down tick by tick."""
    memory = SensoryMemory(2)
    seen = np.array([True, False])
    new = memory.store(seen, None, TICK, np.full(2, 0.2), np.ones(2), np.ones(2))
    np.testing.assert_array_equal(new, [True, False])
    np.testing.assert_array_equal(memory.kind, [WALL_TARGET, NO_TARGET])
    held = []
    for _ in range(5):
        memory.store(np.zeros(2, bool), None, TICK, np.full(2, 0.2), np.ones(2), np.ones(2))
        held.append(bool(memory.has_target[0]))
        assert not memory.has_target[1]
    assert held == [True, True, True, False, False]
    assert memory.time_left_s[0] < 0.0
    # A fish keeps its wall while another sees one.
    memory.store(np.array([False, True]), None, TICK, np.full(2, 0.2), np.ones(2), np.ones(2))
    memory.store(np.array([True, False]), None, TICK, np.full(2, 0.2), np.ones(2), np.ones(2))
    np.testing.assert_array_equal(memory.kind, [WALL_TARGET, WALL_TARGET])


def held_targets():
    """Three fish: 0 chases food 1, 1 holds a wall (its food index still 1
    from before), 2 chases food 2; each with time left on its target."""
    memory = SensoryMemory(3)
    memory.kind[:] = (FOOD_TARGET, WALL_TARGET, FOOD_TARGET)
    memory.food[:] = (1, 1, 2)
    memory.time_left_s[:] = 0.4
    return memory


def test_forgetting_food_drops_only_food_targets_of_the_fish_named():
    memory = held_targets()
    memory.forget_food(np.array([0, 1]), np.array([2.0, 3.0, 4.0]))
    np.testing.assert_array_equal(memory.kind, [NO_TARGET, WALL_TARGET, FOOD_TARGET])
    np.testing.assert_array_equal(memory.time_left_s, [0.0, 0.4, 0.4])
    np.testing.assert_array_equal(memory.food_ignored_s, [2.0, 3.0, 0.0])


def test_eaten_food_is_lost_only_by_the_fish_chasing_it():
    memory = held_targets()
    memory.lose_eaten(np.array([1]))
    np.testing.assert_array_equal(memory.kind, [NO_TARGET, WALL_TARGET, FOOD_TARGET])
    np.testing.assert_array_equal(memory.time_left_s, [0.0, 0.4, 0.4])


def test_food_out_of_sight_is_still_chased_for_the_memory_time():
    memory = SensoryMemory(1)
    store(memory, food=3)
    for _ in range(3):                              # 0.2 s of memory
        store(memory)
        assert memory.kind[0] == FOOD_TARGET and memory.food[0] == 3
    store(memory)
    assert memory.kind[0] == NO_TARGET
