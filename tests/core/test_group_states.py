"""The social model's three group states (issue 11; scripts/group_states.py
makes their pictures): each shows by its figures, over fixed seeds."""

import functools
import statistics

import pytest

from scripts import group_states

SEEDS = (3, 4, 5)


@functools.cache
def figures(state, seed):
    return group_states.state_figures(group_states.run_state(state, seed))


def median(state, figure):
    return statistics.median(figures(state, seed)[figure] for seed in SEEDS)


@pytest.mark.slow
def test_a_school_is_polarised_and_does_not_mill():
    assert median("school", "polarisation") > 0.6
    assert median("school", "milling_index") < 0.35


@pytest.mark.slow
def test_a_swarm_is_close_knit_without_order():
    assert median("swarm", "nearest_neighbour_body_lengths") < 1.0
    assert median("swarm", "polarisation") < 0.45
    assert median("swarm", "milling_index") < 0.3


@pytest.mark.slow
def test_a_mill_turns_around_its_centre():
    assert median("mill", "milling_index") > 0.4
    assert median("mill", "milling_index") > median("mill", "polarisation")


@pytest.mark.parametrize("state", sorted(group_states.STATES))
def test_the_states_differ_only_in_their_social_strengths(state):
    assert set(group_states.STATES[state]) <= {
        "social_attraction_rad", "social_alignment_rad", "social_speed_gain"}
