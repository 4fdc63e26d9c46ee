"""The neighbour grid against a brute-force search: every pair within the
radius exactly once, in the order of query row then neighbour, whatever
the spread of the points (long along one axis, flat along another),
their sign, or where they sit on the cell borders."""

import numpy as np
import pytest

from lifefish_addon.core import social

SEEDS = (0, 1, 2, 3, 4)


def brute_force(position_m, query, radius_m):
    """(row, neighbour) of every fish j != query[row] closer than
    radius_m[row], sorted by row then neighbour."""
    offset = position_m[:, None, :] - position_m[:, query, None]             # (3, K, N)
    distance = np.sqrt(np.sum(offset * offset, axis=0))
    close = distance < radius_m[:, None]
    close[np.arange(query.size), query] = False
    row, neighbour = np.nonzero(close)        # row-major: by row, then neighbour
    return row, neighbour


def check_against_brute_force(position_m, cell_m, query, radius_m):
    grid = social.NeighbourGrid(position_m, cell_m)
    row, neighbour, offset, distance = grid.pairs(query, radius_m)
    expected_row, expected_neighbour = brute_force(position_m, query, radius_m)
    np.testing.assert_array_equal(row, expected_row)
    np.testing.assert_array_equal(neighbour, expected_neighbour)
    np.testing.assert_allclose(offset, position_m[:, neighbour] - position_m[:, query[row]],
                               atol=1e-12)
    np.testing.assert_allclose(distance, np.linalg.norm(offset, axis=0), atol=1e-12)
    return row


# Spreads (m) along x, y, z: each axis in turn the longest and the shortest,
# so that no axis's cell count can stand in for another's.
SPREADS_M = [(0.2, 2.0, 1.0), (2.0, 0.2, 1.0), (0.2, 1.0, 2.0), (1.0, 2.0, 0.2),
             (2.0, 1.0, 0.2), (1.0, 0.2, 2.0)]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("spread_m", SPREADS_M)
@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_pairs_match_brute_force_for_points_spread_unevenly_about_negative_corners(
        seed, spread_m, scale):
    """``scale``: the same layout in a tank ten times larger, cells over 1 m."""
    rng = np.random.default_rng(seed)
    count = 80
    corner_m = rng.uniform(-3.0, -1.0, size=(3, 1))
    position_m = scale * (corner_m + rng.uniform(0.0, 1.0, size=(3, count))
                          * np.array(spread_m)[:, None])
    cell_m = 0.3 * scale
    query = rng.permutation(count)[:50]            # a subset, in no particular order
    radius_m = rng.uniform(cell_m / 3, cell_m, size=query.size)
    row = check_against_brute_force(position_m, cell_m, query, radius_m)
    assert row.size > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_pairs_match_brute_force_for_points_on_the_cell_borders(seed):
    """Points on the lattice of cell corners (and a few between), on both
    sides of zero: each sits exactly on the border of its cells."""
    rng = np.random.default_rng(seed)
    cell_m = 0.25
    lattice = rng.integers(-4, 4, size=(3, 70)).astype(float) * cell_m
    lattice[:, :10] += rng.uniform(0.0, cell_m, size=(3, 10))
    query = np.arange(70)
    radius_m = np.full(70, 0.9 * cell_m) + rng.uniform(0.0, 0.1 * cell_m, size=70)
    row = check_against_brute_force(lattice, cell_m, query, radius_m)
    assert row.size > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_a_radius_wider_than_the_spread_pairs_every_fish_with_every_other(seed):
    rng = np.random.default_rng(seed)
    count = 12
    position_m = rng.uniform(-0.05, 0.05, size=(3, count))
    query = rng.permutation(count)
    row, neighbour, _, _ = social.NeighbourGrid(position_m, 0.5).pairs(query, np.full(count, 0.5))
    np.testing.assert_array_equal(row, np.repeat(np.arange(count), count - 1))
    expected = [np.delete(np.arange(count), query[r]) for r in range(count)]
    np.testing.assert_array_equal(neighbour, np.concatenate(expected))


def test_a_body_exactly_at_the_personal_space_does_not_crowd():
    """``crowding``: a fish is crowded by a body closer than its personal
    space; one exactly that far ahead is not."""
    position_m = np.array([[0.0, 0.5, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    forward = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    exactly = social.crowding(position_m, forward, np.array([0.5, 0.5, 0.5]), np.zeros(3))
    np.testing.assert_array_equal(exactly.crowded, [False, False, False])
    closer = social.crowding(position_m, forward, np.array([0.6, 0.6, 0.6]), np.zeros(3))
    np.testing.assert_array_equal(closer.crowded, [True, False, False])
    np.testing.assert_allclose(closer.offset_m[:, 0], [0.5, 0.0, 0.0])
    np.testing.assert_allclose(closer.distance_m[0], 0.5)
