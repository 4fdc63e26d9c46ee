"""The built zip installs and enables like a user's "Install from Disk"."""

import sys
from types import SimpleNamespace

import addon_utils
import bpy

from conftest import PACKAGE, addon_module, ensure_installed
from layout_check import CheckedLayout

OPERATORS = ("fish_add", "fish_remove", "fish_select", "normalize_rows",
             "preset_apply", "preset_save", "preset_delete", "bake",
             "clear_bake", "add_aquarium")


def test_enabled_from_the_unpacked_zip(installed):
    assert installed.module.__name__ == PACKAGE
    assert PACKAGE in bpy.context.preferences.addons
    assert installed.directory.joinpath("blender_manifest.toml").is_file()
    core = addon_module("core.parameters")
    assert core.__file__.startswith(str(installed.directory))


def test_operators_and_settings_registered(scene):
    for name in OPERATORS:
        operator = getattr(bpy.ops.lifefish, name)
        assert operator.idname() == f"LIFEFISH_OT_{name}"
        assert hasattr(bpy.types, f"LIFEFISH_OT_{name}")
    assert type(scene.lifefish).__name__ == "LIFEFISH_PG_scene"


def test_add_menu_offers_the_aquarium(installed):
    demo = addon_module("blender.operators_demo")
    assert demo.draw_add_menu in bpy.types.VIEW3D_MT_add._dyn_ui_initialize()
    calls = []
    demo.draw_add_menu(SimpleNamespace(layout=CheckedLayout(calls)),
                       bpy.context)
    assert [(call.function, call.operator) for call in calls] == [
        ("operator", "lifefish.add_aquarium")]


def test_command_line_command_registered_and_runs(installed, capsys):
    """``blender -c lifefish ARGS`` calls the registered handler with ARGS;
    the wheel has no ``-c``, so the handler is called as Blender would."""
    package = sys.modules[f"{PACKAGE}.lifefish_addon"]
    assert package._cli_handle is not None
    assert package._run_cli(["presets", "list"]) == 0
    assert "zebrafish" in capsys.readouterr().out
    assert package._run_cli(["presets", "show", "no_such_preset"]) == 1


def test_disable_unregisters_everything_and_enable_restores(scene, installed):
    package = sys.modules[f"{PACKAGE}.lifefish_addon"]
    demo = addon_module("blender.operators_demo")
    addon_utils.disable(PACKAGE, default_set=True)
    try:
        leftovers = [name for name in dir(bpy.types)
                     if name.startswith("LIFEFISH_")]
        assert leftovers == []
        assert not hasattr(bpy.types.Scene, "lifefish")
        assert package._cli_handle is None
        assert demo.draw_add_menu not in \
            bpy.types.VIEW3D_MT_add._dyn_ui_initialize()
    finally:
        ensure_installed(installed.repository_dir)
    assert hasattr(bpy.types, "LIFEFISH_OT_bake")
    assert hasattr(bpy.context.scene, "lifefish")
