"""Artist controls as values (core/artist.py): a control field's metadata,
the range of each control with its ends included or excluded as documented,
and error messages that name the control, its limit with its unit, and the
value given."""

import re

import pytest

from lifefish_addon.core import artist
from lifefish_addon.core.artist import ArtistControls, controls_from_dict
from lifefish_addon.core.parameters import ParameterError

CONTROL_NAMES = ("cruise_speed_body_lengths_per_s", "activity", "turn_tightness",
                 "depth_preference", "depth_spread", "sociality")


def exactly(message):
    """A ``pytest.raises`` match for the whole of ``message``."""
    return "^" + re.escape(message) + "$"


def test_a_control_field_starts_not_moved_and_keeps_its_metadata():
    """_control gives a field whose default is None (not moved), with every
    piece of metadata the interface and the validation read; a control
    given no unit has none and its minimum is inclusive."""
    speed = artist._control("How fast", "L/s", minimum=0.0, maximum=20.0,
                            exclusive_minimum=True, neutral=2.0)
    assert speed.default is None
    assert dict(speed.metadata) == {
        "doc": "How fast", "unit": "L/s", "minimum": 0.0, "maximum": 20.0,
        "exclusive_minimum": True, "neutral": 2.0, "choices": ()}
    where = artist._control("Where", choices=("up", "down"))
    assert where.default is None
    assert dict(where.metadata) == {
        "doc": "Where", "unit": "", "minimum": None, "maximum": None,
        "exclusive_minimum": False, "neutral": None, "choices": ("up", "down")}


@pytest.mark.parametrize("name, value", [
    ("activity", 0.0), ("activity", 1.0),
    ("turn_tightness", 0.0), ("turn_tightness", 1.0),
    ("depth_spread", 0.0), ("depth_spread", 1.0),
    ("sociality", 0.0), ("sociality", 1.0),
    ("cruise_speed_body_lengths_per_s", 1e-6), ("cruise_speed_body_lengths_per_s", 20.0),
])
def test_each_end_of_a_controls_range_is_accepted(name, value):
    """The documented ranges include their ends (0-1 controls at 0 and 1,
    the cruise speed at 20 L/s); only the cruise speed's 0 is excluded."""
    assert getattr(controls_from_dict({name: value}), name) == value


@pytest.mark.parametrize("values, message", [
    ({"cruise_speed_body_lengths_per_s": 0.0},
     "cruise_speed_body_lengths_per_s: must be greater than 0 L/s, got 0"),
    ({"cruise_speed_body_lengths_per_s": 25},
     "cruise_speed_body_lengths_per_s: must be at most 20 L/s, got 25"),
    ({"activity": 1.5}, "activity: must be at most 1, got 1.5"),
    ({"turn_tightness": -0.1}, "turn_tightness: must be at least 0, got -0.1"),
    ({"depth_spread": float("inf")}, "depth_spread: must be a finite number, got inf"),
])
def test_an_out_of_range_control_is_refused_with_its_limit_and_unit(values, message):
    with pytest.raises(ParameterError, match=exactly(message)):
        controls_from_dict(values)


@pytest.mark.parametrize("value, shown", [(True, "True"), ("high", "'high'")])
def test_controls_built_directly_refuse_a_flag_or_a_word(value, shown):
    """ArtistControls built without controls_from_dict are checked by
    validate(): a bool is no number (although Python counts it as an int),
    nor is a string."""
    with pytest.raises(ParameterError,
                       match=exactly(f"sociality: must be a finite number, got {shown}")):
        ArtistControls(sociality=value).validate()


def test_unknown_controls_are_listed_with_the_known_ones():
    with pytest.raises(ParameterError, match=exactly(
            "unknown artist control(s): schooling, speed; the controls are "
            + ", ".join(CONTROL_NAMES))):
        controls_from_dict({"speed": 2.0, "schooling": 0.5, "activity": 0.5})
