"""Issue 16's bug table, made by hand: each bug in a scratch copy, and the
tests named for what it breaks, which must fail.

Usage (from the repository root; the core bugs run in .venvs/core, the
Blender one in .venvs/bpy-5.0.1):

    .venvs/core/bin/python scripts/bug_table.py [--only NAME]

For each bug it copies the repository's files (those git tracks or would
track) to a temporary folder, with a link to .venvs, replaces one piece of source text there
(the text must occur exactly once: a stale entry is reported, never
skipped), and runs the named tests with pytest, first without the bug (they
must pass) and then with it, and prints whether they caught it. Exits 1 if a bug was not caught or an entry is stale. The repository is
never changed.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
CORE, BLENDER = ".venvs/core", ".venvs/bpy-5.0.1"


@dataclass(frozen=True)
class Bug:
    name: str
    path: str              # relative to the repository
    correct: str           # source text as it is
    broken: str            # what the bug makes of it
    tests: tuple[str, ...]
    environment: str = CORE


SIMULATION = "lifefish_addon/core/simulation.py"
BUGS = (
    Bug("no maximum angular speed", "lifefish_addon/core/locomotion.py",
        "return turn_rate * np.minimum(1.0, max_rate / np.maximum(rate, 1e-300))",
        "return turn_rate",
        ("tests/core/test_locomotion.py::test_the_turn_rate_never_exceeds_its_maximum",
         "tests/core/test_simulation.py::test_the_turn_rate_never_exceeds_its_maximum_in_a_run")),
    Bug("no maximum pitch", "lifefish_addon/core/locomotion.py",
        "pitch = np.minimum(np.maximum(free_pitch, -self.max_pitch), self.max_pitch)",
        "pitch = free_pitch",
        ("tests/core/test_locomotion.py::test_the_pitch_holds_at_its_limit_and_its_rate_stops",
         "tests/core/test_simulation.py::test_the_pitch_stays_within_its_limit_while_the_fish_swims")),
    Bug("field of view ignored", SIMULATION,
        "self.cos_half_fov = np.cos(0.5 * p.field_of_view_rad)",
        "self.cos_half_fov = np.full(p.count, -1.0)",
        ("tests/core/test_simulation.py::test_a_fish_does_not_see_food_behind_it",)),
    Bug("B_omega of eq. 16 ignored", SIMULATION,
        "rate * p.slowdown_rotational_gain))", "rate))",
        ("tests/core/test_simulation.py::test_slowdown_stops_a_turn_b_omega_times_faster_in_a_run",)),
    Bug("the target-oriented deflection ranges ignored", SIMULATION,
        "self.theta_range = np.column_stack((p.theta_deflection_rad,\n"
        "                                            p.target_theta_deflection_rad))\n"
        "        self.phi_range = np.column_stack((p.phi_deflection_rad,\n"
        "                                          p.target_phi_deflection_rad))",
        "self.theta_range = np.column_stack((p.theta_deflection_rad,\n"
        "                                            p.theta_deflection_rad))\n"
        "        self.phi_range = np.column_stack((p.phi_deflection_rad,\n"
        "                                          p.phi_deflection_rad))",
        ("tests/core/test_simulation.py::test_target_kicks_use_the_target_deflection_ranges",)),
    Bug("a new stimulus no longer interrupts the running module", SIMULATION,
        "self._decide(stimulus | self._touched, wall_view, walls)",
        "self._decide(np.zeros_like(stimulus), wall_view, walls)",
        ("tests/core/test_simulation.py::test_a_new_stimulus_ends_the_running_module",)),
    Bug("eaten food never used up", SIMULATION,
        "self._food_available[eaten] = False", "pass",
        ("tests/core/test_simulation.py::test_eaten_food_is_gone",)),
    Bug("orientation not interpolated between ticks", SIMULATION,
        "output.yaw_pitch_quaternion(state.yaw, state.pitch)",
        "output.yaw_pitch_quaternion(motion.attitude[0], motion.attitude[1])",
        ("tests/core/test_simulation.py::test_frame_rates_between_ticks_sample_position_and_orientation",)),
    Bug("scene.render.fps_base ignored", "lifefish_addon/blender/jobs.py",
        "fps = scene.render.fps / scene.render.fps_base", "fps = scene.render.fps",
        ("tests/blender/test_frame_rates.py",), environment=BLENDER),
    Bug("rotational drag sign flipped", "lifefish_addon/core/locomotion.py",
        "decay_less_one = np.expm1(-self.turn_damping * t)",
        "decay_less_one = np.expm1(self.turn_damping * t)",
        ("tests/core/test_locomotion.py::test_an_undriven_turn_dies_out_and_never_grows",)),
    Bug("posture-bias sign flipped", "lifefish_addon/core/decision.py",
        "return HALF_PI - deflection[1], HALF_PI + deflection[0]",
        "return HALF_PI + deflection[1], HALF_PI + deflection[0]",
        ("tests/core/test_decision.py::test_steering_deflects_the_force_towards_the_aim_eqs_3_4",
         "tests/core/test_simulation.py::test_the_posture_bias_levels_a_pitched_fish_as_it_kicks")),
)


def repository_files() -> list[str]:
    """The repository's files as git sees them, untracked new ones included."""
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                            cwd=REPO_ROOT, capture_output=True, text=True, check=True)
    return [name for name in listed.stdout.splitlines() if (REPO_ROOT / name).is_file()]


def run(bug: Bug) -> tuple[str, float]:
    """'caught', 'NOT CAUGHT' or 'stale: ...', and the seconds the tests took."""
    with tempfile.TemporaryDirectory(prefix="lifefish-bug-") as folder:
        scratch = Path(folder)
        for name in repository_files():
            (scratch / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO_ROOT / name, scratch / name)
        (scratch / ".venvs").symlink_to(REPO_ROOT / ".venvs", target_is_directory=True)
        source = scratch / bug.path
        text = source.read_text("utf-8")
        count = text.count(bug.correct)
        if count != 1:
            return f"stale: the source text occurs {count} times in {bug.path}", 0.0
        command = [str(REPO_ROOT / bug.environment / "bin" / "python"), "-m", "pytest",
                   "-q", "-x", "-p", "no:cacheprovider", *bug.tests]
        control = subprocess.run(command, cwd=scratch, capture_output=True, text=True)
        if control.returncode != 0:
            return f"stale: the tests fail without the bug (exit {control.returncode})", 0.0
        source.write_text(text.replace(bug.correct, bug.broken), "utf-8")
        began = time.perf_counter()
        result = subprocess.run(command, cwd=scratch, capture_output=True, text=True)
        seconds = time.perf_counter() - began
    if result.returncode == 1:
        return "caught", seconds
    if result.returncode == 0:
        return "NOT CAUGHT", seconds
    return f"stale: pytest exited {result.returncode} ({result.stdout.strip()[-200:]})", seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run only the bug whose name contains this")
    args = parser.parse_args(argv)
    bugs = [bug for bug in BUGS if args.only is None or args.only in bug.name]
    failures = 0
    for bug in bugs:
        outcome, seconds = run(bug)
        failures += outcome != "caught"
        tests = ", ".join(test.split("::")[-1] for test in bug.tests)
        print(f"{bug.name:56} {outcome:12} {seconds:5.1f} s  {tests}", flush=True)
    print(f"{len(bugs) - failures} of {len(bugs)} bugs caught")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
