"""Presets: the exact text of every problem message (file, dotted key, and a
reason that names the problem once, with the choices and the value it got),
and a problem found further on in a file or a chain still reported."""

import dataclasses
from pathlib import Path

import pytest

from lifefish_addon.core import artist, presets
from lifefish_addon.core.parameters import GROUPS, FishParameters, fields_in_group
from lifefish_addon.core.presets import (PresetError, load_preset, save_user_preset,
                                         validate_preset_file)
from test_presets import write


def only_problem(path: Path) -> str:
    problems = validate_preset_file(path)
    assert len(problems) == 1, problems
    return problems[0]


def holds(group: str) -> str:
    return ", ".join(spec.name for spec in fields_in_group(group))


LONG_40 = "x" * 40
LONG_41 = "y" * 41

EXACT_PROBLEMS = [
    # (file text, the message after "<file>: ")
    ('colour = "red"\n', "colour: unknown key; top-level keys are name, description "
     "and parent, parameters go in their section"),
    ('par = "base"\n', "par: unknown key; top-level keys are name, description and "
     "parent, parameters go in their section"),
    ("[forces]\nforce_n = 0.01\n", "forces: unknown section (did you mean 'force'?); "
     f"the sections are controls, {', '.join(GROUPS)}"),
    ("[force]\nforse_n = 0.01\n", "force.forse_n: unknown parameter (did you mean "
     f"'force_n'?); section [force] holds {holds('force')}"),
    ("[controls]\nactivty = 0.5\n", "controls.activty: unknown artist control (did you "
     f"mean 'activity'?); section [controls] holds {', '.join(artist.control_names())}"),
    ("controls = 3\n", "controls: must be a section [controls], got integer 3"),
    ("[controls]\nactivity = 2.0\n", "controls.activity: must be at most 1, got 2"),
    ("[body]\nmass_kg = -0.5\n", "body.mass_kg: must be greater than 0 kg, got -0.5"),
    ("[body]\nmass_kg = {grams = 4}\n", "body.mass_kg: must be a number, got a table"),
    (f'[body]\nmass_kg = "{LONG_40}"\n',
     f"body.mass_kg: must be a number, got string '{LONG_40}'"),
    (f'[body]\nmass_kg = "{LONG_41}"\n',
     f"body.mass_kg: must be a number, got string '{LONG_41[:37]}...'"),
    ("[behaviour]\ninitial_distribution = [0.5, 0.5, 0.0]\n",
     "behaviour.initial_distribution: must have 4 numbers (one per motion module), "
     "got 3"),
    ("[behaviour]\nmodule_duration_s = 3\n",
     "behaviour.module_duration_s: must be an array of 4 numbers (one per motion "
     "module), got integer 3"),
    ("[behaviour]\nmodule_duration_s = [0.1, 0.2, true, 0.3]\n",
     "behaviour.module_duration_s: entry 2 (cruise) must be a number, got boolean true"),
    ("[behaviour]\nfree_transition = 3\n",
     "behaviour.free_transition: must be an array of 4 rows of 4 numbers (row: current "
     "module, column: next), got integer 3"),
]


@pytest.mark.parametrize("text, message", EXACT_PROBLEMS,
                         ids=[case[1][:40] for case in EXACT_PROBLEMS])
def test_a_problem_message_names_the_key_once_with_choices_and_value(tmp_path, text,
                                                                     message):
    """The whole message: no doubled parameter name, no stray text, the known
    choices listed with ', ', a guess only when a choice is close."""
    path = write(tmp_path / "bad.toml", text)
    assert only_problem(path) == f"{path}: {message}"


def test_every_bad_control_of_a_section_is_reported(tmp_path):
    """An unknown or invalid control does not hide the ones after it."""
    path = write(tmp_path / "bad.toml", "[controls]\nactivty = 0.5\nactivity = 2.0\n"
                 "turn_tightness = 'tight'\nsociality = 0.5\n")
    problems = validate_preset_file(path)
    assert [problem.split(": ")[1] for problem in problems] == [
        "controls.activty", "controls.activity", "controls.turn_tightness"]


def test_a_cycle_message_shows_the_chain(tmp_path):
    write(tmp_path / "a.toml", 'parent = "b"\n')
    b = write(tmp_path / "b.toml", 'parent = "a"\n')
    with pytest.raises(PresetError) as caught:
        load_preset("a", tmp_path)
    assert str(caught.value) == f"{b}: parent: the parent chain is a cycle: a -> b -> a"


def test_a_cycle_above_the_preset_is_found_reading_each_file_once(tmp_path, monkeypatch):
    """a -> b -> c -> b: the cycle does not pass through the preset loaded."""
    write(tmp_path / "a.toml", 'parent = "b"\n')
    write(tmp_path / "b.toml", 'parent = "c"\n')
    c = write(tmp_path / "c.toml", 'parent = "b"\n')
    read = []
    parse_file = presets._parse_file

    def counting_parse(path):
        read.append(Path(path).stem)
        if len(read) > 10:
            raise RuntimeError(f"the chain never ends: {read}")
        return parse_file(path)

    monkeypatch.setattr(presets, "_parse_file", counting_parse)
    with pytest.raises(PresetError) as caught:
        load_preset("a", tmp_path)
    assert str(caught.value) == f"{c}: parent: the parent chain is a cycle: " \
        "a -> b -> c -> b"
    assert read == ["a", "b", "c"]


def test_a_parent_in_the_user_folder_is_found_for_a_file_elsewhere(tmp_path):
    """Parents are looked up among the user presets too, not only beside the file."""
    user = tmp_path / "user"
    write(user / "base.toml", "[body]\nmass_kg = 0.05\n[controls]\nactivity = 0.2\n")
    child = write(tmp_path / "shop" / "child.toml", 'parent = "base"\n')
    assert validate_preset_file(child, user) == []
    _, controls = presets.load_preset_parts(child, user)
    assert controls == artist.ArtistControls(activity=0.2)
    assert load_preset(child, user).mass_kg == 0.05


def never_kicks_text() -> str:
    return ("[controls]\ncruise_speed_body_lengths_per_s = 1.0\n[behaviour]\n"
            "free_transition = [[0, 1, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0]]\n"
            "initial_distribution = [0, 1, 0, 0]\n")


def test_controls_that_cannot_apply_are_reported_by_the_presets_file(tmp_path):
    path = write(tmp_path / "stuck.toml", never_kicks_text())
    with pytest.raises(PresetError) as caught:
        load_preset("stuck", tmp_path)
    assert caught.value.source == str(path)
    assert caught.value.key == "controls"
    assert caught.value.reason.startswith(
        "cruise_speed_body_lengths_per_s: the fish never kicks")


@pytest.mark.parametrize("name, source", [
    ("", "''"), ("a/b", "a/b"), (5, "5"), (None, "None"),
    (Path("mine"), repr(Path("mine")))])
def test_a_bad_name_is_shown_as_given(tmp_path, name, source):
    """Text as it is ('' for none), anything else by its repr."""
    with pytest.raises(PresetError) as caught:
        save_user_preset(name, FishParameters(), tmp_path)
    assert caught.value.source == source
    assert str(caught.value) == (
        f"{source}: name: is not a valid preset name: use up to 64 letters, digits, "
        "spaces, '-' and '_', starting with a letter or digit")


def test_an_unknown_name_lists_every_preset_a_name_reaches(tmp_path):
    write(tmp_path / "mine.toml", "")
    with pytest.raises(PresetError) as caught:
        load_preset("no such fish", tmp_path)
    known = ", ".join(name for name, _source in presets.preset_names(tmp_path))
    assert "mine" in known.split(", ")
    assert str(caught.value) == ("no such fish: no shipped or user preset with this "
                                 f"name (known: {known})")


def test_with_no_presets_at_all_the_known_list_says_none(tmp_path, monkeypatch):
    monkeypatch.setattr(presets, "shipped_presets_dir", lambda: tmp_path / "none")
    with pytest.raises(PresetError) as caught:
        load_preset("fish")
    assert str(caught.value) == ("fish: no shipped or user preset with this name "
                                 "(known: none)")


def test_save_refusals_name_the_preset_the_key_and_the_reason(tmp_path):
    with pytest.raises(PresetError) as caught:
        save_user_preset("Zebrafish", FishParameters(), tmp_path)
    assert str(caught.value) == ("Zebrafish: name: would shadow the shipped preset "
                                 "of that name; choose another name")
    assert (caught.value.source, caught.value.key) == ("Zebrafish", "name")
    with pytest.raises(PresetError) as caught:
        save_user_preset("mine", FishParameters(), tmp_path, description=5)
    assert str(caught.value) == "mine: description: must be text, got integer 5"
    assert (caught.value.source, caught.value.key) == ("mine", "description")
    with pytest.raises(PresetError) as caught:
        save_user_preset("mine", {"mass_kg": 0.1}, tmp_path)
    assert str(caught.value) == "mine: needs FishParameters, got dict"
    assert (caught.value.source, caught.value.key) == ("mine", None)
    with pytest.raises(PresetError) as caught:
        save_user_preset("mine", FishParameters(), tmp_path, controls={"activity": 0.5})
    assert str(caught.value) == "mine: controls: needs ArtistControls, got dict"
    assert (caught.value.source, caught.value.key) == ("mine", "controls")
    assert list(tmp_path.iterdir()) == []


def test_save_refuses_controls_that_cannot_apply_by_the_presets_name(tmp_path):
    never_kicks = FishParameters().replace(free_transition=((0, 1, 0, 0),) * 4,
                                           initial_distribution=(0, 1, 0, 0))
    with pytest.raises(PresetError) as caught:
        save_user_preset("stuck", never_kicks, tmp_path, "",
                         artist.ArtistControls(cruise_speed_body_lengths_per_s=1.0))
    assert (caught.value.source, caught.value.key) == ("stuck", "controls")


def test_save_refuses_a_description_that_is_not_unicode_text(tmp_path):
    with pytest.raises(PresetError) as caught:
        save_user_preset("odd", FishParameters(), tmp_path, description="half \ud800")
    assert str(caught.value) == "odd: description: is not valid Unicode text"
    assert caught.value.reason == "is not valid Unicode text"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("field, value, key, reason", [
    ("mass_kg", -1.0, "body.mass_kg", "must be greater than 0 kg, got -1"),
    ("module_duration_s", (-1.0, 0.45, 0.6, 0.3), "behaviour.module_duration_s",
     "entry 0 (acceleration): must be greater than 0 s, got -1")])
def test_save_refuses_invalid_parameters_by_their_dotted_key(tmp_path, field, value, key,
                                                            reason):
    broken = dataclasses.replace(FishParameters(), **{field: value})
    with pytest.raises(PresetError) as caught:
        save_user_preset("broken", broken, tmp_path)
    assert (caught.value.source, caught.value.key, caught.value.reason) == (
        "broken", key, reason)


def test_delete_refuses_a_shipped_preset_and_says_which_can_go(tmp_path):
    with pytest.raises(PresetError) as caught:
        presets.delete_user_preset("zebrafish", tmp_path)
    assert str(caught.value) == ("zebrafish: is a shipped preset; only user presets "
                                 "can be deleted")
