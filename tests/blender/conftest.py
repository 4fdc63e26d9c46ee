"""LifeFish installed the way a user's "Install from Disk" installs it.

Once per session: Blender's own ``blender_ext.py`` (from the installed bpy)
builds the extension zip; an extensions repository is created in a
temporary folder, the zip is unpacked into it as ``lifefish`` and
``bl_ext.<repo>.lifefish`` is enabled with ``addon_utils``. Tests then drive
the add-on through ``bpy.ops.lifefish.*``.

Before every test the ``scene`` fixture loads the factory startup file with
no data (``wm.read_homefile(use_factory_startup=True, use_empty=True)``).
``wm.read_factory_settings`` is not used between tests: it also resets the
preferences, which removes the test repository and disables the extension
(seen on 4.2.23, 4.5.4 and 5.0.1).

Blender's user folder is pointed at a temporary folder (through
``BLENDER_USER_RESOURCES``, read when bpy is first imported) so user presets
written by the tests never touch the real user's files.
"""

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

if "bpy" not in sys.modules:
    _USER_RESOURCES = tempfile.mkdtemp(prefix="lifefish-blender-user-")
    os.environ["BLENDER_USER_RESOURCES"] = _USER_RESOURCES
    atexit.register(shutil.rmtree, _USER_RESOURCES, ignore_errors=True)

bpy = pytest.importorskip("bpy")

from extension_install import (EXTENSION_ID, PACKAGE,  # noqa: E402,F401
                               addon_module, ensure_installed, uninstall,
                               unpack)

REPO_ROOT = Path(__file__).resolve().parents[2]
ZIP_NAME = "lifefish-0.1.0.zip"


def blender_ext_script():
    """Blender's extension validator/builder shipped in this bpy.

    (``bpy.__file__`` is Blender's ``scripts/modules/bpy/__init__.py`` once
    the module is imported, so the scripts folder is asked for instead.)
    """
    return (Path(bpy.utils.system_resource('SCRIPTS'))
            / "addons_core/bl_pkg/cli/blender_ext.py")


def run_blender_ext(*arguments):
    """Run blender_ext.py with this Python; returns the CompletedProcess."""
    return subprocess.run([sys.executable, str(blender_ext_script()),
                           *map(str, arguments)],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="session")
def built_zip(tmp_path_factory):
    """The extension zip, built from the repository by ``blender_ext.py build``."""
    output = tmp_path_factory.mktemp("build") / ZIP_NAME
    process = run_blender_ext("build", "--source-dir", REPO_ROOT,
                              "--output-filepath", output)
    assert process.returncode == 0, process.stdout + process.stderr
    assert output.is_file()
    return output


class Installed:
    """Where and as what the extension was installed."""

    def __init__(self, module, repository_dir):
        self.module = module
        self.repository_dir = repository_dir
        self.directory = repository_dir / EXTENSION_ID


@pytest.fixture(scope="session")
def installed(built_zip, tmp_path_factory):
    """The built zip installed into a temporary repository and enabled."""
    repository_dir = tmp_path_factory.mktemp("extensions")
    unpack(built_zip, repository_dir)
    ensure_installed(repository_dir)
    yield Installed(sys.modules[PACKAGE], repository_dir)
    uninstall()


@pytest.fixture
def scene(installed):
    """A clean, empty scene (factory startup, no data), LifeFish enabled."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    ensure_installed(installed.repository_dir)
    current = bpy.context.scene
    assert len(bpy.data.objects) == 0
    assert hasattr(current, "lifefish")
    return current


AQUARIUM_FRAMES = (1, 48)
"""Frame range of the ``aquarium`` fixture."""


@pytest.fixture
def aquarium(scene):
    """The demo aquarium with three fish, frames 1-48 at 24 fps."""
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_start, scene.frame_end = AQUARIUM_FRAMES
    assert bpy.ops.lifefish.add_aquarium(fish_count=3, seed=11) == {'FINISHED'}
    return scene
