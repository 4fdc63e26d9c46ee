"""Test set-up shared by every test: the repository root on sys.path.

Tests import the add-on as ``lifefish_addon`` (inside Blender it is
``bl_ext.<repo>.lifefish.lifefish_addon``; its imports are relative so both work).
"""

import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent

if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))
