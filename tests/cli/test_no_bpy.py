"""The core and the numpy-only commands never import Blender.

Run in a fresh interpreter, so modules other tests imported do not count.
In the core environment bpy is not even installed; in the bpy environments
this proves the same by looking at sys.modules.
"""

import pkgutil
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]

BLENDER_MODULES = ("bpy", "mathutils", "bmesh", "_bpy")


def _blender_modules_after(code: str) -> list[str]:
    probe = (f"import sys\n{code}\n"
             f"print(sorted(m for m in sys.modules if m.split('.')[0] in {BLENDER_MODULES!r}))")
    result = subprocess.run([sys.executable, "-c", probe], cwd=REPO_ROOT,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    return eval(result.stdout.strip().splitlines()[-1])


def test_every_core_module_imports_without_bpy():
    core_dir = REPO_ROOT / "lifefish_addon" / "core"
    names = [info.name for info in pkgutil.iter_modules([str(core_dir)])]
    assert {"simulation", "parameters", "presets", "analysis", "trajectory"} <= set(names)
    imports = "\n".join(f"import lifefish_addon.core.{name}" for name in names)
    assert _blender_modules_after(imports) == []


def test_cli_and_report_import_without_bpy():
    assert _blender_modules_after("import lifefish_addon.cli, lifefish_addon.report") == []


def test_simulate_command_runs_without_bpy(tmp_path):
    output = tmp_path / "t.npz"
    code = (f"from lifefish_addon import cli\n"
            f"assert cli.main(['simulate', '--fish', '2', '--seconds', '1', "
            f"'--output', {str(output)!r}]) == 0")
    assert _blender_modules_after(code) == []
    assert output.is_file()
