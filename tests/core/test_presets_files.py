"""Presets on disk: the text a saved file holds (readable strings, every line
commented with unit and meaning), how it is written (a hidden temporary beside
it, a plain 0644 file, clear errors and nothing left behind), what the menu
lists, and what is read as a path rather than a name."""

import errno
import os
import stat
import tomllib
from pathlib import Path

import pytest

from lifefish_addon.core import artist, presets
from lifefish_addon.core.parameters import FishParameters, parameter_fields
from lifefish_addon.core.presets import (PresetError, list_presets, load_preset,
                                         preset_to_toml, save_user_preset,
                                         validate_preset_file)
from test_presets import write


def comment(metadata) -> str:
    """'<unit>; <meaning>', or the meaning alone for a quantity without unit."""
    return "; ".join(part for part in (metadata["unit"], metadata["doc"]) if part)


# --- the saved text -------------------------------------------------------------

def test_the_text_starts_with_its_header_and_states_radians():
    lines = preset_to_toml(FishParameters()).splitlines()
    assert lines[0] == "# LifeFish preset, saved by LifeFish. Angles in radians."


def test_without_a_name_or_controls_the_text_has_an_empty_description_only():
    text = preset_to_toml(FishParameters())
    document = tomllib.loads(text)
    assert "name" not in document and "controls" not in document
    assert document["description"] == ""


def test_moved_controls_keep_the_header_name_and_description():
    text = preset_to_toml(FishParameters(), "mine", "calm",
                          artist.ArtistControls(activity=0.2))
    lines = text.splitlines()
    assert lines[:3] == ["# LifeFish preset, saved by LifeFish. Angles in radians.",
                         'name = "mine"', 'description = "calm"']
    assert "[controls]  # artist controls, applied over the parameters below" in lines
    document = tomllib.loads(text)
    assert (document["name"], document["description"]) == ("mine", "calm")


def test_every_parameter_line_is_commented_with_its_unit_and_meaning():
    params = FishParameters()
    lines = preset_to_toml(params).splitlines()
    for spec in parameter_fields():
        if getattr(params, spec.name) is None:
            assert f"# {spec.name} not set ({comment(spec.metadata)})" in lines
            continue
        line = next(line for line in lines if line.startswith(f"{spec.name} = "))
        assert line.endswith(f"  # {comment(spec.metadata)}"), line
    assert any(not spec.metadata["unit"] for spec in parameter_fields())


def test_every_moved_control_line_is_commented_with_its_unit_and_meaning():
    controls = artist.ArtistControls(cruise_speed_body_lengths_per_s=1.5, activity=0.2,
                                     depth_preference="bottom")
    lines = preset_to_toml(FishParameters(), controls=controls).splitlines()
    for spec in artist.control_fields():
        if spec.name in controls.moved():
            line = next(line for line in lines if line.startswith(f"{spec.name} = "))
            assert line.endswith(f"  # {comment(spec.metadata)}"), line


def test_a_description_is_written_readably_and_reads_back_exactly():
    """Plain text as it is; quotes, backslashes and control characters escaped
    so the file stays valid TOML."""
    assert 'description = "two words, ñ and ~"' in preset_to_toml(
        FishParameters(), description="two words, ñ and ~").splitlines()
    awkward = 'tab\t "quote" back\\slash\nbell\x07 delete\x7f escape\x1b end'
    text = preset_to_toml(FishParameters(), description=awkward)
    assert tomllib.loads(text)["description"] == awkward
    assert "\\u007f" in text and "\\u0007" in text


# --- writing --------------------------------------------------------------------

def test_a_saved_preset_has_an_empty_description_unless_given(tmp_path):
    path = save_user_preset("plain", FishParameters(), tmp_path)
    assert tomllib.loads(path.read_text("utf-8"))["description"] == ""


def test_a_name_of_the_longest_length_is_accepted(tmp_path):
    name = "n" * presets.MAX_NAME_LENGTH
    path = save_user_preset(name, FishParameters(), tmp_path)
    assert load_preset(name, tmp_path) == FishParameters()
    assert path.name == f"{name}.toml"


def test_the_user_folder_is_made_with_its_parents(tmp_path):
    path = save_user_preset("deep", FishParameters(), tmp_path / "a" / "b")
    assert path == tmp_path / "a" / "b" / "deep.toml" and path.is_file()


def test_a_saved_file_is_readable_by_all_and_executable_by_none(tmp_path):
    path = save_user_preset("mine", FishParameters(), tmp_path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_the_file_is_renamed_from_a_hidden_temporary_beside_it(tmp_path, monkeypatch):
    """Same folder, so the rename is atomic; hidden and named after the preset."""
    renames = []
    replace = os.replace

    def recording_replace(source, target):
        renames.append((Path(source), Path(target)))
        replace(source, target)

    monkeypatch.setattr(os, "replace", recording_replace)
    target = save_user_preset("mine", FishParameters(), tmp_path)
    [(temporary, renamed)] = renames
    assert renamed == target
    assert temporary.parent == tmp_path
    assert temporary.name.startswith(".mine.") and temporary.name.endswith(".tmp")


def test_a_failed_write_says_so_and_leaves_nothing(tmp_path, monkeypatch):
    def failing_fsync(descriptor):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(PresetError) as caught:
        save_user_preset("mine", FishParameters(), tmp_path)
    target = tmp_path / "mine.toml"
    assert str(caught.value) == f"{target}: cannot be written (Input/output error)"
    assert (caught.value.source, caught.value.key) == (str(target), None)
    assert list(tmp_path.iterdir()) == []


def test_a_temporary_that_vanished_before_the_rename_is_a_write_error(tmp_path,
                                                                      monkeypatch):
    def vanishing_replace(source, target):
        os.unlink(source)
        raise FileNotFoundError(errno.ENOENT, "No such file or directory")

    monkeypatch.setattr(os, "replace", vanishing_replace)
    with pytest.raises(PresetError, match=r"cannot be written \(No such file or "):
        save_user_preset("mine", FishParameters(), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_a_failed_delete_says_so_and_keeps_the_file(tmp_path, monkeypatch):
    path = save_user_preset("mine", FishParameters(), tmp_path)

    def refusing_unlink(self, missing_ok=False):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(Path, "unlink", refusing_unlink)
    with pytest.raises(PresetError) as caught:
        presets.delete_user_preset("mine", tmp_path)
    assert str(caught.value) == f"{path}: cannot be deleted (Permission denied)"
    assert (caught.value.source, caught.value.key) == (str(path), None)
    assert path.is_file()


def test_a_folder_in_place_of_a_file_cannot_be_read(tmp_path):
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    assert validate_preset_file(folder) == [f"{folder}: cannot be read (Is a directory)"]


# --- the menu -------------------------------------------------------------------

def test_the_menu_shows_what_a_file_says_or_nothing(tmp_path):
    """No description (or a non-text one) shows as empty, a non-text parent as
    none, an unreadable file by the reason it cannot be read."""
    write(tmp_path / "bare.toml", "")
    write(tmp_path / "odd.toml", "description = 5\nparent = 7\n")
    broken = write(tmp_path / "broken.toml", "[body\n")
    user = {info.name: info for info in list_presets(tmp_path) if info.source == "user"}
    assert (user["bare"].description, user["bare"].parent) == ("", None)
    assert (user["odd"].description, user["odd"].parent) == ("", None)
    assert user["broken"].path == broken
    assert user["broken"].description.startswith("(unreadable: is not valid TOML")


def test_only_toml_files_with_preset_names_are_listed(tmp_path):
    write(tmp_path / "mine.toml", "")
    write(tmp_path / "notes.txt", "")
    write(tmp_path / "bad.name.toml", "")
    (tmp_path / "folder.toml").mkdir()
    user = [info.name for info in list_presets(tmp_path) if info.source == "user"]
    assert user == ["mine"]


# --- names and paths ------------------------------------------------------------

def test_a_path_given_as_text_is_read_as_a_path(tmp_path, monkeypatch):
    path = write(tmp_path / "shop" / "mine.toml", "[body]\nmass_kg = 0.05\n")
    assert load_preset(str(path)).mass_kg == 0.05
    monkeypatch.chdir(tmp_path / "shop")
    assert load_preset("mine.toml").mass_kg == 0.05


@pytest.mark.parametrize("text, is_path", [
    ("shop/mine", True), ("shop\\mine", True), ("mine.toml", True), ("mine", False)])
def test_on_windows_either_slash_makes_a_path(monkeypatch, text, is_path):
    monkeypatch.setattr(os, "sep", "\\")
    assert presets._looks_like_path(text) is is_path
