"""The extension passes Blender's own validator and builds a clean zip."""

import tomllib
import zipfile

from conftest import REPO_ROOT, ZIP_NAME, run_blender_ext

FORBIDDEN_PARTS = ("tests/", "benchmarks/", "scripts/", ".ci/", ".venvs/",
                   "out/", "__pycache__/", "requirements/", ".git/")


def test_validator_accepts_the_repository():
    process = run_blender_ext("validate", REPO_ROOT)
    assert process.returncode == 0, process.stdout + process.stderr
    assert "Success" in process.stdout


def test_manifest_names_the_extension():
    manifest = tomllib.loads((REPO_ROOT / "blender_manifest.toml").read_text())
    assert manifest["id"] == "lifefish"
    assert manifest["type"] == "add-on"
    assert manifest["blender_version_min"] == "4.2.0"
    assert f"{manifest['id']}-{manifest['version']}.zip" == ZIP_NAME
    assert len(manifest["tagline"]) <= 64
    assert not manifest["tagline"].endswith(".")


def test_zip_holds_the_add_on_and_presets_only(built_zip):
    assert built_zip.name == ZIP_NAME
    with zipfile.ZipFile(built_zip) as archive:
        names = set(archive.namelist())
    assert {"__init__.py", "blender_manifest.toml",
            "lifefish_addon/__init__.py"} <= names
    sources = {path.relative_to(REPO_ROOT).as_posix()
               for path in (REPO_ROOT / "lifefish_addon").rglob("*.py")
               if "__pycache__" not in path.parts}
    assert sources and sources <= names, sorted(sources - names)
    shipped_presets = {path.relative_to(REPO_ROOT).as_posix()
                       for path in (REPO_ROOT / "presets").glob("*.toml")}
    assert shipped_presets and shipped_presets <= names
    unwanted = sorted(name for name in names
                      if any(part in "/" + name for part in
                             ("/" + p for p in FORBIDDEN_PARTS))
                      or name.endswith((".pyc", ".md", ".npz", ".blend")))
    assert unwanted == []
