"""Schools (issue 11): the shipped schooling presets school, their bodies
keep apart, and without the social terms the same fish do not; statistics
over fixed seeds."""

import functools
import statistics

import pytest

from lifefish_addon.core import analysis, presets, social
from lifefish_addon.core.random_streams import fish_seeds
from lifefish_addon.core.simulation import simulate
from lifefish_addon.core.tank import Tank

SEEDS = (3, 4, 5)


@functools.cache
def group(name: str, fish: int, seed: int, sociable: bool = True) -> dict:
    """The ``group`` summary of ``fish`` fish of a preset, 120 s at 30 fps
    in the default tank; not ``sociable``: the fish ignoring each other."""
    params = presets.load_preset(name)
    if not sociable:
        params = params.replace(**social.SOLITARY)
    traj = simulate([params] * fish, fish_seeds(seed, fish), Tank(), 120.0, 30.0,
                    seed=seed)
    return analysis.analyze(traj)["group"]


def median_over_seeds(name, fish, *keys, sociable=True):
    values = []
    for seed in SEEDS:
        value = group(name, fish, seed, sociable)
        for key in keys:
            value = value[key]
        values.append(value)
    return statistics.median(values)


@pytest.mark.slow
def test_thirty_neon_tetras_school_and_keep_their_bodies_apart():
    assert median_over_seeds("neon_tetra", 30, "polarisation", "second_half_mean") > 0.6
    spacing = median_over_seeds("neon_tetra", 30, "nearest_neighbour_body_lengths",
                                "median")
    assert 0.5 < spacing < 3.0
    assert median_over_seeds("neon_tetra", 30, "overlap_fraction") < 0.005


@pytest.mark.slow
def test_without_the_social_terms_the_same_tetras_swim_each_alone():
    assert median_over_seeds("neon_tetra", 30, "polarisation", "second_half_mean",
                             sociable=False) < 0.35
    alone = median_over_seeds("neon_tetra", 30, "nearest_neighbour_body_lengths",
                              "median", sociable=False)
    together = median_over_seeds("neon_tetra", 30, "nearest_neighbour_body_lengths",
                                 "median")
    assert together < 0.6 * alone


@pytest.mark.slow
@pytest.mark.parametrize("name", ["zebrafish", "goldfish"])
def test_shoaling_species_gather(name):
    apart = median_over_seeds(name, 12, "nearest_neighbour_body_lengths", "median",
                              sociable=False)
    assert median_over_seeds(name, 12, "nearest_neighbour_body_lengths", "median") < apart


@pytest.mark.slow
@pytest.mark.parametrize("name", ["angelfish", "clownfish"])
def test_solitary_species_keep_their_distance(name):
    alone = median_over_seeds(name, 8, "nearest_neighbour_body_lengths", "p10",
                              sociable=False)
    assert median_over_seeds(name, 8, "nearest_neighbour_body_lengths", "p10") > alone


@pytest.mark.parametrize("name", ["P1", "P2", "P3", "sapphire_devil"])
def test_the_papers_patterns_stay_solitary(name):
    params = presets.load_preset(name)
    assert params == params.replace(**social.SOLITARY)
