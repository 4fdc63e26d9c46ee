"""Species presets: fish parameters as validated TOML files.

A preset file holds three optional top-level keys, ``name`` (if given, it
must equal the file name without ``.toml``), ``description`` and ``parent``
(the name of a preset it refines), and one section per parameter group
(:data:`parameters.GROUPS`) whose keys are the :class:`FishParameters` fields
of that group. A preset may set any subset of the parameters: the rest come
from its parent chain, then from the defaults. An optional section
``[controls]`` holds the artist controls the preset moves
(:class:`artist.ArtistControls`; along the parent chain a child's control
replaces its parent's): :func:`load_preset` gives the parameters with them
applied, :func:`load_preset_parts` the paper parameters and the controls
apart, as the Blender panel shows them.

Files are only ever parsed as data with the standard library's ``tomllib``;
nothing in them is executed. Every key and every value is checked, and a
problem is reported as ``"<file>: <key>: <reason>"`` with the key dotted as
``section.parameter``.

Shipped presets live in ``presets/`` beside the ``lifefish_addon`` package
(also inside the built extension zip); user presets live in a folder the
caller chooses (the Blender side uses the extension's user folder). A user
preset never shadows a shipped one: shipped names are refused on save.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import os
import re
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import artist
from .motion_modules import MODULE_COUNT, MODULE_NAMES
from .parameters import (
    GROUPS,
    FishParameters,
    ParameterError,
    fields_in_group,
    from_dict,
    matrix_field_names,
    vector_field_names,
    parameter_fields,
)

PRESET_SUFFIX = ".toml"
"""File name extension of a preset file."""

MAX_NAME_LENGTH = 64
"""Longest accepted preset name, in characters."""

META_KEYS = ("name", "description", "parent")
"""The top-level keys a preset file may hold besides its sections."""

CONTROLS_SECTION = "controls"
"""The section holding the artist controls a preset moves."""

_NAME_PATTERN = re.compile(r"[^\W_]([\w -]*[\w-])?")
"""Letters, digits, space, '-' and '_'; starts with a letter or digit and
does not end with a space."""

_GROUP_OF = {spec.name: spec.metadata["group"] for spec in parameter_fields()}
_VECTOR_FIELDS = vector_field_names()


class PresetError(ValueError):
    """A preset is missing, unreadable or invalid.

    The message is ``"<file>: <key>: <reason>"`` (the file's path, or the
    preset's name when no file is involved); ``key`` is None for a problem
    with the whole file, and the message is then ``"<file>: <reason>"``.
    """

    def __init__(self, source: str | os.PathLike, key: str | None,
                 reason: str):
        self.source = str(source)
        self.key = key
        self.reason = reason
        if key:
            super().__init__(f"{self.source}: {key}: {reason}")
        else:
            super().__init__(f"{self.source}: {reason}")


@dataclass(frozen=True)
class PresetInfo:
    """What a preset menu shows about one preset file."""

    name: str
    """The preset's name: its file name without ``.toml``."""
    path: Path
    source: str
    """``'shipped'`` or ``'user'``."""
    description: str
    parent: str | None


@dataclass(frozen=True)
class _PresetFile:
    """One parsed preset file: its valid entries and every problem found."""

    path: Path
    parent: str | None
    values: dict[str, Any]
    problems: tuple[PresetError, ...]
    controls: dict[str, Any] = dataclasses.field(default_factory=dict)


def shipped_presets_dir() -> Path:
    """The ``presets/`` folder next to the ``lifefish_addon`` package."""
    return Path(__file__).resolve().parents[2] / "presets"


def list_presets(user_dir: Path | None = None) -> list[PresetInfo]:
    """Every preset that a name can reach: shipped ones first, by name.

    A user file whose name is not a valid preset name, or that has the name
    of a shipped preset (it could never be loaded by name), is not listed.
    """
    return [_info(path, source) for path, source in _reachable_files(user_dir)]


def preset_names(user_dir: Path | None = None) -> list[tuple[str, str]]:
    """(name, source) of the presets of :func:`list_presets`, in its order,
    without reading the files (for menus that are drawn again and again)."""
    return [(path.stem, source) for path, source in _reachable_files(user_dir)]


def load_preset(name_or_path: str | os.PathLike,
                user_dir: Path | None = None) -> FishParameters:
    """The validated parameters of a preset, its parent chain applied.

    ``name_or_path`` is a preset name (looked up among the shipped presets,
    then in ``user_dir``) or the path of a ``.toml`` file. Parameters the
    chain does not set keep their defaults. Raises :class:`PresetError` for
    the first problem found (see :func:`validate_preset_file` for all).
    """
    parameters, controls = load_preset_parts(name_or_path, user_dir)
    try:
        return artist.apply(parameters, controls)
    except ParameterError as error:
        raise PresetError(_locate(name_or_path, user_dir), CONTROLS_SECTION,
                          str(error)) from None


def load_preset_parts(name_or_path: str | os.PathLike, user_dir: Path | None = None
                      ) -> tuple[FishParameters, artist.ArtistControls]:
    """The preset's paper parameters (its sections, parent chain applied)
    and its artist controls (its ``[controls]``, parent chain applied),
    each validated; see :func:`load_preset`."""
    preset = _parse_file(_locate(name_or_path, user_dir))
    if preset.problems:
        raise preset.problems[0]
    values: dict[str, Any] = {}
    controls: dict[str, Any] = {}
    for link in reversed(_chain(preset, user_dir)):
        values.update(link.values)
        controls.update(link.controls)
    # Each value was validated alone when its file was read (_check_section),
    # and no check spans fields, so from_dict cannot refuse the merged chain.
    return from_dict(values), artist.controls_from_dict(controls)


def resolve_preset_values(name_or_path: str | os.PathLike,
                          user_dir: Path | None = None) -> dict[str, Any]:
    """Every parameter of a preset by name, fully resolved (matrices as
    nested lists): what ``presets show`` prints."""
    return load_preset(name_or_path, user_dir).to_dict()


def validate_preset_file(path: str | os.PathLike,
                         user_dir: Path | None = None) -> list[str]:
    """Every problem of a preset file, one message each; [] if it is valid.

    The parent chain is checked too (parents are looked up among the shipped
    presets, then in ``user_dir``, then beside the file).
    """
    try:
        preset = _parse_file(Path(path))
    except PresetError as error:
        return [str(error)]
    messages = [str(problem) for problem in preset.problems]
    try:
        _chain(preset, user_dir)
    except PresetError as error:
        messages.append(str(error))
    return messages


def save_user_preset(name: str, params: FishParameters, user_dir: Path,
                     description: str = "",
                     controls: artist.ArtistControls | None = None) -> Path:
    """Write ``params`` (and the moved ``controls``) as the user preset
    ``name``; returns the file's path.

    Every parameter is written (no parent), so the preset keeps its values
    when the defaults of a later LifeFish change. An existing user preset of
    that name is replaced. The file is written atomically: on any error
    nothing is written.
    """
    _check_name(name)
    if name.casefold() in {path.stem.casefold()
                           for path in _preset_files(shipped_presets_dir())}:
        raise PresetError(name, "name",
                          "would shadow the shipped preset of that name; "
                          "choose another name")
    if not isinstance(description, str):
        raise PresetError(name, "description", "must be text, got "
                          f"{_describe(description)}")
    if not isinstance(params, FishParameters):
        raise PresetError(name, None, "needs FishParameters, got "
                          f"{type(params).__name__}")
    try:
        params.validate()
    except ParameterError as error:
        raise _parameter_problem(name, error) from None
    controls = controls or artist.ArtistControls()
    if not isinstance(controls, artist.ArtistControls):
        raise PresetError(name, CONTROLS_SECTION, "needs ArtistControls, got "
                          f"{type(controls).__name__}")
    try:
        artist.apply(params, controls)
    except ParameterError as error:
        raise PresetError(name, CONTROLS_SECTION, str(error)) from None
    try:
        data = preset_to_toml(params, name, description, controls).encode("utf-8")
    except UnicodeEncodeError:
        raise PresetError(name, "description",
                          "is not valid Unicode text") from None
    target = Path(user_dir) / f"{name}{PRESET_SUFFIX}"
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _write_atomically(target, data)
    except OSError as error:
        raise PresetError(target, None,
                          f"cannot be written ({error.strerror or error})"
                          ) from None
    return target


def delete_user_preset(name: str, user_dir: Path) -> Path:
    """Delete the user preset ``name``; returns the path it had."""
    _check_name(name)
    if (shipped_presets_dir() / f"{name}{PRESET_SUFFIX}").is_file():
        raise PresetError(name, None, "is a shipped preset; only user "
                          "presets can be deleted")
    path = Path(user_dir) / f"{name}{PRESET_SUFFIX}"
    if not path.is_file():
        raise PresetError(name, None,
                          f"no user preset with this name in {user_dir}")
    try:
        path.unlink()
    except OSError as error:
        raise PresetError(path, None,
                          f"cannot be deleted ({error.strerror or error})"
                          ) from None
    return path


def preset_to_toml(params: FishParameters, name: str = "", description: str = "",
                   controls: artist.ArtistControls | None = None) -> str:
    """The text of a preset file holding every parameter of ``params``,
    grouped in sections, each line commented with its unit and meaning, and
    the moved ``controls`` in ``[controls]``."""
    lines = ["# LifeFish preset, saved by LifeFish. Angles in radians."]
    if name:
        lines.append(f"name = {_toml_string(name)}")
    lines.append(f"description = {_toml_string(description)}")
    moved = controls.moved() if controls is not None else {}
    if moved:
        lines += ["", f"[{CONTROLS_SECTION}]  # artist controls, applied over the "
                  "parameters below"]
        for spec in artist.control_fields():
            if spec.name in moved:
                value = moved[spec.name]
                text = _toml_string(value) if isinstance(value, str) else _toml_float(value)
                unit = f"{spec.metadata['unit']}; " if spec.metadata["unit"] else ""
                lines.append(f"{spec.name} = {text}  # {unit}{spec.metadata['doc']}")
    for group in GROUPS:
        lines += ["", f"[{group}]"]
        for spec in fields_in_group(group):
            lines += _toml_parameter(spec, getattr(params, spec.name))
    return "\n".join(lines) + "\n"


# --- reading and checking ----------------------------------------------------

def _read_document(path: Path) -> dict[str, Any]:
    """The TOML document in ``path``; PresetError if it is not one."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise PresetError(path, None, "no such file") from None
    except OSError as error:
        raise PresetError(path, None,
                          f"cannot be read ({error.strerror or error})"
                          ) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise PresetError(path, None,
                          f"is not UTF-8 text (byte 0x{data[error.start]:02x}"
                          f" at offset {error.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise PresetError(path, None, f"is not valid TOML: {error}") from None


def _parse_file(path: Path) -> _PresetFile:
    """Read and check one file (not its parents); problems are collected."""
    return _check_document(_read_document(path), path)


def _check_document(document: dict[str, Any], path: Path) -> _PresetFile:
    problems: list[PresetError] = []
    values: dict[str, Any] = {}
    controls: dict[str, Any] = {}
    meta: dict[str, str] = {}
    for key, value in document.items():
        if key == CONTROLS_SECTION:
            if isinstance(value, dict):
                _check_controls(value, path, controls, problems)
            else:
                problems.append(PresetError(
                    path, key, f"must be a section [{key}], got {_describe(value)}"))
        elif key in META_KEYS:
            reason = _check_meta(key, value, path)
            if reason:
                problems.append(PresetError(path, key, reason))
            else:
                meta[key] = value
        elif key in GROUPS:
            if isinstance(value, dict):
                _check_section(key, value, path, values, problems)
            else:
                problems.append(PresetError(
                    path, key, f"must be a section [{key}], got "
                    f"{_describe(value)}"))
        elif key in _GROUP_OF:
            problems.append(PresetError(
                path, key, f"must be inside section [{_GROUP_OF[key]}]"))
        elif isinstance(value, dict):
            problems.append(PresetError(
                path, key, "unknown section"
                + _suggestion(key, GROUPS + (CONTROLS_SECTION,))
                + f"; the sections are {CONTROLS_SECTION}, {', '.join(GROUPS)}"))
        else:
            problems.append(PresetError(
                path, key, "unknown key" + _suggestion(key, META_KEYS)
                + "; top-level keys are name, description and parent, "
                "parameters go in their section"))
    return _PresetFile(path=path, parent=meta.get("parent"), values=values,
                       problems=tuple(problems), controls=controls)


def _check_controls(section: dict[str, Any], path: Path, controls: dict[str, Any],
                    problems: list[PresetError]) -> None:
    """Check the ``[controls]`` section: each key a control, each value valid."""
    names = artist.control_names()
    for name, value in section.items():
        key = f"{CONTROLS_SECTION}.{name}"
        if name not in names:
            problems.append(PresetError(
                path, key, "unknown artist control" + _suggestion(name, names)
                + f"; section [{CONTROLS_SECTION}] holds {', '.join(names)}"))
            continue
        try:
            artist.controls_from_dict({name: value})
        except ParameterError as error:
            problems.append(PresetError(path, key, _strip_name(name, str(error))))
            continue
        controls[name] = value


def _check_meta(key: str, value: Any, path: Path) -> str | None:
    if not isinstance(value, str):
        return f"must be a string, got {_describe(value)}"
    if key == "name" and value != path.stem:
        return (f"{value!r} does not match the file name {path.name!r} "
                f"(a preset's name is its file name without {PRESET_SUFFIX})")
    if key == "parent" and not _is_valid_name(value):
        return (f"must be the name of a preset (letters, digits, space, - "
                f"and _), got {value!r}")
    return None


def _check_section(group: str, section: dict[str, Any], path: Path,
                   values: dict[str, Any],
                   problems: list[PresetError]) -> None:
    for name, value in section.items():
        key = f"{group}.{name}"
        home = _GROUP_OF.get(name)
        if home is None:
            known = [spec.name for spec in fields_in_group(group)]
            problems.append(PresetError(
                path, key, "unknown parameter" + _suggestion(name, _GROUP_OF)
                + f"; section [{group}] holds {', '.join(known)}"))
        elif home != group:
            problems.append(PresetError(
                path, key, f"belongs in section [{home}], not [{group}]"))
        else:
            reason = _check_value(name, value)
            if reason:
                problems.append(PresetError(path, key, reason))
            else:
                values[name] = value


def _check_value(name: str, value: Any) -> str | None:
    """Why ``value`` is not valid for parameter ``name``, or None."""
    if name in matrix_field_names():
        reason = _check_rows(value)
    elif name in _VECTOR_FIELDS:
        reason = _check_numbers(value, "")
    else:
        reason = _check_number(value)
    if reason:
        return reason
    try:
        FishParameters().replace(**{name: value})
    except ParameterError as error:
        return _strip_name(name, str(error))
    return None


def _check_number(value: Any) -> str | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"must be a number, got {_describe(value)}"
    return None


def _check_numbers(value: Any, label: str) -> str | None:
    """A list of MODULE_COUNT numbers (a vector, or row ``label``)."""
    where = f"{label} " if label else ""
    if not isinstance(value, list):
        return (f"{where}must be an array of {MODULE_COUNT} numbers (one per "
                f"motion module), got {_describe(value)}")
    if len(value) != MODULE_COUNT:
        return (f"{where}must have {MODULE_COUNT} numbers (one per motion "
                f"module), got {len(value)}")
    for index, item in enumerate(value):
        if _check_number(item):
            return (f"{where}entry {index} ({MODULE_NAMES[index]}) must be a"
                    f" number, got {_describe(item)}")
    return None


def _check_rows(value: Any) -> str | None:
    if not isinstance(value, list) or len(value) != MODULE_COUNT:
        return (f"must be an array of {MODULE_COUNT} rows of {MODULE_COUNT} "
                f"numbers (row: current module, column: next), got "
                f"{_describe(value)}")
    for index, row in enumerate(value):
        reason = _check_numbers(row, f"row {index} ({MODULE_NAMES[index]})")
        if reason:
            return reason
    return None


def _strip_name(name: str, message: str) -> str:
    prefix = f"{name}: "
    return message[len(prefix):] if message.startswith(prefix) else message


def _parameter_problem(source: str | os.PathLike,
                       error: ParameterError) -> PresetError:
    """A ParameterError ('field: reason') as a PresetError with a dotted key."""
    name, _, reason = str(error).partition(": ")
    if name in _GROUP_OF and reason:
        return PresetError(source, f"{_GROUP_OF[name]}.{name}", reason)
    return PresetError(source, None, str(error))


def _describe(value: Any) -> str:
    """A TOML value's type and a short rendering, for messages."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"string {shown!r}"
    if isinstance(value, int):
        return f"integer {value}"
    if isinstance(value, float):
        return f"float {value!r}"
    if isinstance(value, list):
        return f"an array of {len(value)} item(s)"
    if isinstance(value, dict):
        return "a table"
    return f"a date/time {value}"


def _suggestion(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.75)
    return f" (did you mean {close[0]!r}?)" if close else ""


# --- finding files ----------------------------------------------------------

def _is_valid_name(name: Any) -> bool:
    return (isinstance(name, str) and len(name) <= MAX_NAME_LENGTH
            and _NAME_PATTERN.fullmatch(name) is not None)


def _check_name(name: Any) -> None:
    if not _is_valid_name(name):
        raise PresetError(
            repr(name) if not isinstance(name, str) else (name or "''"),
            "name", f"is not a valid preset name: use up to "
            f"{MAX_NAME_LENGTH} letters, digits, spaces, '-' and '_', "
            f"starting with a letter or digit")


def _preset_files(directory: Path) -> list[Path]:
    """The preset files of a folder whose names are valid, sorted by name."""
    if not directory.is_dir():
        return []
    files = [path for path in directory.iterdir()
             if path.suffix == PRESET_SUFFIX and path.is_file()
             and _is_valid_name(path.stem)]
    return sorted(files, key=lambda path: (path.stem.casefold(), path.stem))


def _reachable_files(user_dir: Path | None) -> list[tuple[Path, str]]:
    """(file, 'shipped' or 'user') of every preset a name can reach."""
    shipped = _preset_files(shipped_presets_dir())
    shipped_names = {path.stem.casefold() for path in shipped}
    files = [(path, "shipped") for path in shipped]
    if user_dir is not None:
        files += [(path, "user") for path in _preset_files(Path(user_dir))
                  if path.stem.casefold() not in shipped_names]
    return files


def _search_folders(user_dir: Path | None) -> list[Path]:
    """Where a preset name is looked up: the shipped presets, then the user's."""
    folders = [shipped_presets_dir()]
    if user_dir is not None:
        folders.append(Path(user_dir))
    return folders


def _find_file(name: str, folders: list[Path]) -> Path | None:
    """The first ``<name>.toml`` among ``folders``, or None."""
    for folder in folders:
        candidate = folder / f"{name}{PRESET_SUFFIX}"
        if candidate.is_file():
            return candidate
    return None


def _info(path: Path, source: str) -> PresetInfo:
    try:
        document = _read_document(path)
    except PresetError as error:
        return PresetInfo(path.stem, path, source,
                          f"(unreadable: {error.reason})", None)
    description = document.get("description", "")
    parent = document.get("parent")
    return PresetInfo(
        name=path.stem, path=path, source=source,
        description=description if isinstance(description, str) else "",
        parent=parent if isinstance(parent, str) else None)


def _looks_like_path(name_or_path: Any) -> bool:
    if isinstance(name_or_path, os.PathLike):
        return True
    text = str(name_or_path)
    return (text.endswith(PRESET_SUFFIX) or "/" in text or os.sep in text)


def _locate(name_or_path: Any, user_dir: Path | None) -> Path:
    """The file of a preset given by name or by path."""
    if _looks_like_path(name_or_path):
        return Path(name_or_path)
    _check_name(name_or_path)
    found = _find_file(name_or_path, _search_folders(user_dir))
    if found is not None:
        return found
    known = ", ".join(name for name, _source in preset_names(user_dir))
    raise PresetError(name_or_path, None,
                      f"no shipped or user preset with this name "
                      f"(known: {known or 'none'})")


def _chain(preset: _PresetFile, user_dir: Path | None) -> list[_PresetFile]:
    """``preset`` and its ancestors, child first.

    Raises PresetError for a missing parent, a cycle or an invalid ancestor
    (the message names the file at fault).
    """
    chain = [preset]
    seen = [preset.path.resolve()]
    while chain[-1].parent is not None:
        child = chain[-1]
        parent_path = _locate_parent(child, user_dir)
        if parent_path.resolve() in seen:
            names = [link.path.stem for link in chain] + [parent_path.stem]
            raise PresetError(child.path, "parent",
                              "the parent chain is a cycle: "
                              + " -> ".join(names))
        seen.append(parent_path.resolve())
        parent = _parse_file(parent_path)
        if parent.problems:
            raise parent.problems[0]
        chain.append(parent)
    return chain


def _locate_parent(child: _PresetFile, user_dir: Path | None) -> Path:
    found = _find_file(child.parent,
                       _search_folders(user_dir) + [child.path.parent])
    if found is not None:
        return found
    raise PresetError(child.path, "parent",
                      f"no preset named {child.parent!r} (looked among the "
                      f"shipped presets, the user presets and beside the "
                      f"file)")


# --- writing ------------------------------------------------------------------

_STRING_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t",
                   "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_string(text: str) -> str:
    """A TOML basic string."""
    out = []
    for char in text:
        if char in _STRING_ESCAPES:
            out.append(_STRING_ESCAPES[char])
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml_float(value: float) -> str:
    """A float that reads back exactly: repr gives the shortest such text,
    and it is always valid TOML for a finite value."""
    return repr(float(value))


def _toml_parameter(spec: dataclasses.Field, value: Any) -> list[str]:
    meta = spec.metadata
    unit = f"{meta['unit']}; " if meta["unit"] else ""
    comment = f"  # {unit}{meta['doc']}"
    if value is None:
        return [f"# {spec.name} not set ({unit}{meta['doc']})"]
    if spec.name in matrix_field_names():
        rows = [f"    [{', '.join(_toml_float(x) for x in row)}],  "
                f"# from {MODULE_NAMES[index]}"
                for index, row in enumerate(value)]
        return [f"{spec.name} = [{comment}", *rows, "]"]
    if spec.name in _VECTOR_FIELDS:
        return [f"{spec.name} = [{', '.join(_toml_float(x) for x in value)}]"
                f"{comment}"]
    return [f"{spec.name} = {_toml_float(value)}{comment}"]


def _write_atomically(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` through a temporary file and a rename."""
    handle, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.stem}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, 0o644)
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
