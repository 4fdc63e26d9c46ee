"""Set-up shared by the core tests."""

import pytest

from lifefish_addon.core import artist


@pytest.fixture(autouse=True)
def fresh_artist_rules():
    """Each test computes artist.apply afresh: its cache would otherwise hand a
    test the result of an earlier test (and, under mutation testing, where each
    mutant runs in a process forked after a clean run, the clean code's result)."""
    artist.apply.cache_clear()
