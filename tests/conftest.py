"""Test set-up shared by every test: the repository root on sys.path.

Tests import the add-on as ``lifefish_addon`` (inside Blender it is
``bl_ext.<repo>.lifefish.lifefish_addon``; its imports are relative so both work).
"""

import os
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

_EXIT_STATUS = pytest.StashKey[int]()


# Blender 4.2 crashes (SIGSEGV) and 4.5 deadlocks while the process exits if
# any class or property is still registered, whatever the tests' results
# (seen with bpy 4.2.23 and 4.5.4; 5.0.1 exits cleanly). So once pytest has
# written every report, a process that imported bpy ends at once with
# pytest's own exit status, skipping Blender's exit-time destructors.
def pytest_sessionfinish(session, exitstatus):
    session.config.stash[_EXIT_STATUS] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    if "bpy" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(config.stash.get(_EXIT_STATUS, 0))


SKIP_SLOW_VARIABLE = "LIFEFISH_SKIP_SLOW"
"""Set to 1 (scripts/mutation sets it), the tests marked slow are left out."""


def pytest_collection_modifyitems(config, items):
    if os.environ.get(SKIP_SLOW_VARIABLE) != "1":
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]
