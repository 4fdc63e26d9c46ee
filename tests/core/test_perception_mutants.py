"""Food on small hand-made inputs: which particle a passing snout eats, what
a fish sees with no food about, and dot products in all three dimensions."""

import math

import numpy as np

from lifefish_addon.core import perception

EAT_M = 0.02


def eaten(food, start=(0.0, 0.0, 0.0), end=(0.1, 0.0, 0.0), eat_m=EAT_M):
    """Who eats each particle when one snout moves from ``start`` to ``end``."""
    food = np.array(food, float).reshape(-1, 3)
    return perception.food_eaten(np.array(start, float)[:, None], np.array(end, float)[:, None],
                                 food, np.ones(food.shape[0], bool), np.array([eat_m]))


def test_dot_products_sum_all_three_components():
    a = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 2.0]])
    b = np.array([[4.0, 1.0], [5.0, 1.0], [6.0, -3.0]])
    np.testing.assert_array_equal(perception.dot(a, b), [32.0, -6.0])


def test_food_is_eaten_along_the_path_not_on_its_line_before_or_after_it():
    # The snout moves 0.1 m along +x; every particle lies on that line.
    food = [[-0.05, 0.0, 0.0],      # well behind the start
            [-0.01, 0.0, 0.0],      # just behind the start, within the eat distance
            [0.05, 0.0, 0.0],       # passed through
            [0.11, 0.0, 0.0],       # just beyond the end, within the eat distance
            [0.2, 0.0, 0.0]]        # well beyond the end
    np.testing.assert_array_equal(eaten(food), [perception.NO_FOOD, 0, 0, 0, perception.NO_FOOD])


def test_food_off_the_end_of_the_path_is_measured_from_the_end():
    # 0.015 m beyond the end and 0.015 m aside: 0.021 m from the end, out of reach,
    # though only 0.015 m from the line the snout travels.
    assert eaten([[0.115, 0.015, 0.0]])[0] == perception.NO_FOOD
    assert eaten([[0.11, 0.015, 0.0]])[0] == 0                 # 0.018 m from the end
    assert eaten([[-0.015, 0.015, 0.0]])[0] == perception.NO_FOOD


def test_food_above_the_path_is_eaten_within_the_eat_distance_only():
    assert eaten([[0.05, 0.0, 0.015]])[0] == 0
    assert eaten([[0.05, 0.0, 0.03]])[0] == perception.NO_FOOD
    assert eaten([[0.05, 0.0, -0.03]])[0] == perception.NO_FOOD


def test_of_two_fish_passing_a_particle_the_closer_eats_it_whichever_its_index():
    start = np.array([[0.0, 0.0], [0.015, 0.005], [0.0, 0.0]])
    end = np.array([[0.1, 0.1], [0.015, 0.005], [0.0, 0.0]])
    food = np.array([[0.05, 0.0, 0.0], [0.05, 0.02, 0.0]])
    eater = perception.food_eaten(start, end, food, np.ones(2, bool), np.full(2, EAT_M))
    np.testing.assert_array_equal(eater, [1, 0])


def test_with_no_food_nothing_is_eaten_and_the_answer_indexes_the_food():
    food = np.zeros((0, 3))
    eater = perception.food_eaten(np.zeros((3, 2)), np.ones((3, 2)), food, np.zeros(0, bool),
                                  np.full(2, EAT_M))
    assert eater.shape == (0,)
    assert np.issubdtype(eater.dtype, np.integer)
    assert food[eater].shape == (0, 3)


def test_with_no_food_every_fish_sees_none():
    position = np.zeros((3, 2))
    forward = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    for food, available in ((np.zeros((0, 3)), np.zeros(0, bool)),
                            (np.array([[0.05, 0.0, 0.0]]), np.array([False]))):
        seen = perception.nearest_visible_food(position, forward, food, available,
                                               np.ones(2), np.full(2, math.cos(2.1)))
        assert seen.shape == (2,)
        np.testing.assert_array_equal(seen, perception.NO_FOOD)


def test_food_above_a_fish_heading_up_is_seen_by_its_full_distance():
    position = np.zeros((3, 1))
    up = np.array([[0.0], [0.0], [1.0]])
    food = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.1], [0.2, 0.0, 0.0]])
    seen = perception.nearest_visible_food(position, up, food, np.ones(3, bool),
                                           np.array([0.5]), np.array([math.cos(1.0)]))
    assert seen[0] == 1
    # Out of range straight above: not seen, though nothing else is in view.
    seen = perception.nearest_visible_food(position, up, food[:1], np.ones(1, bool),
                                           np.array([0.25]), np.array([math.cos(1.0)]))
    assert seen[0] == perception.NO_FOOD
