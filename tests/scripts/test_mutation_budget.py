"""The mutation run's test budget (scripts/mutation_driver.py): which tests
judge a mutant."""

import importlib.util
import sys
from pathlib import Path

import pytest

_DRIVER = Path(__file__).resolve().parents[2] / "scripts" / "mutation_driver.py"
_spec = importlib.util.spec_from_file_location("mutation_driver", _DRIVER)
mutation_driver = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = mutation_driver     # its dataclasses look themselves up there
_spec.loader.exec_module(mutation_driver)

DURATIONS = {"slow": 5.0, "fast": 0.1, "medium": 1.0, "quick": 0.5}


def test_the_fastest_tests_are_kept_until_the_budget_is_spent():
    chosen = mutation_driver.tests_within_budget(DURATIONS, DURATIONS, 1.6)
    assert chosen == {"fast", "quick", "medium"}


def test_a_budget_smaller_than_every_test_keeps_the_fastest_one():
    assert mutation_driver.tests_within_budget(["slow", "medium"], DURATIONS, 0.2) == {"medium"}


@pytest.mark.parametrize("budget", [0.0, 100.0])
def test_no_budget_or_a_large_one_keeps_every_test(budget):
    assert mutation_driver.tests_within_budget(DURATIONS, DURATIONS, budget) == set(DURATIONS)


def test_a_test_without_a_recorded_duration_counts_as_instant():
    assert mutation_driver.tests_within_budget(["new", "slow"], DURATIONS, 1.0) == {"new"}
