"""Mutation testing of lifefish_addon/core with mutmut, per module, cached.

Run through ``scripts/mutation`` (which makes .venvs/mutation first); see
``scripts/mutation --help``. Not part of the default test run.

How it works:

- The work directory ``.mutation/`` (git-ignored) holds mutmut's
  configuration and its ``mutants/`` tree, which is the cache: mutmut copies
  the package there with every function of the core rewritten so that an
  environment variable selects one mutant at a time, and records a verdict
  for each mutant in ``mutants/lifefish_addon/core/<module>.py.meta``.
- Every core module is mutated (cheap, and only files changed since the last
  run are regenerated), but only the mutants of the selected modules are
  tested, each against the tests/core tests that call the mutated function
  (mutmut records which tests call which function), fastest first, stopping
  at the first failure.
- The tests marked ``slow`` (whole-system statistical runs of several
  seconds each: species tables, schools) are left out (tests/conftest.py,
  LIFEFISH_SKIP_SLOW): they would fall outside any mutant's budget, and
  leaving them out makes mutmut's map of which tests call which function
  (a run of the whole core suite) take minutes less.
- Each mutant is judged by the fastest of those tests whose clean run times
  add up to the test budget (``--budget``, :data:`TEST_BUDGET_S`; 0 for
  every test). Without it a surviving mutant of the simulation runs some 160
  tests, 420 s of them, and the run takes hours; with it a survivor costs a
  few seconds. A mutant the budget lets survive may still fail a slower
  test: the score is of the tests a mutant meets within the budget.
- What a rerun tests again: mutants of functions whose source changed (mutmut
  resets them), mutants never tested, and, when the tests (or presets)
  changed since the module was last tested, the mutants that were not killed.
  Killed mutants of unchanged functions keep their verdict; ``--fresh``
  retests everything (after removing or loosening a test).
- ``tests/core/mutation-equivalent.txt`` lists the mutants that cannot be
  killed because they do not change behaviour, one a line:
  ``<mutant name> <function hash> <why>``. The function hash ties the claim
  to the code it was made about: when the function changes the entry goes
  stale and is reported, not counted.

Score per module = (killed + timed out) / (mutants - equivalent).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
WORK_DIR = REPO_ROOT / ".mutation"
MUTANTS_DIR = WORK_DIR / "mutants"
CORE = Path("lifefish_addon") / "core"
EQUIVALENT_FILE = REPO_ROOT / "tests" / "core" / "mutation-equivalent.txt"
TESTS = "tests/core"
"""The tests every mutant is judged by (the core's own, no Blender)."""

DEFAULT_MODULES = ("simulation", "perception", "decision", "locomotion", "memory",
                   "output", "body_wave", "social", "water", "guides", "trig")
"""The model modules, tested when no module is named. Paths relative to
lifefish_addon/core, without .py; edit this list when the model's modules
change."""

TEST_BUDGET_S = 3.0
"""Seconds of clean test time each mutant is judged by (the fastest tests
that call its function, at least one); see --budget."""

TIMEOUT_MULTIPLIER = 5.0
"""A mutant whose tests take longer than this many times their clean run
time (plus 1 s) is stopped and counted as killed by timeout."""

INPUT_GLOBS = ("tests/conftest.py", "tests/pytest.ini", "tests/core/**/*.py",
               "presets/**/*.toml")
"""Files besides the core whose change makes survivors worth retesting."""

MUTMUT_CONFIG = f"""\
# Written by scripts/mutation_driver.py; edits are overwritten.
[mutmut]
source_paths = lifefish_addon
only_mutate = {CORE.as_posix()}/*
also_copy =
    presets
    benchmarks
    scripts
pytest_add_cli_args_test_selection = {TESTS}
pytest_add_cli_args = -p no:cacheprovider
timeout_multiplier = {TIMEOUT_MULTIPLIER}
use_git_change_detection = false
"""

STATE_FILE = WORK_DIR / "lifefish-state.json"
"""The inputs fingerprint each module was last tested with, and the one
mutmut's test-to-function map was collected with."""

KILLED, TIMEOUT, SURVIVED, NO_TESTS, NOT_CHECKED, OTHER = (
    "killed", "timeout", "survived", "no tests", "not checked", "other")
_STATUS_BY_EXIT_CODE = {1: KILLED, 3: KILLED, 0: SURVIVED, 5: NO_TESTS, 33: NO_TESTS,
                        None: NOT_CHECKED, 36: TIMEOUT, -24: TIMEOUT, 24: TIMEOUT,
                        152: TIMEOUT, 255: TIMEOUT}
"""mutmut 3.8's exit codes (mutmut/stats.py); anything else (a crash, a
segfault, an interrupt) is OTHER."""


def status_of(exit_code: int | None) -> str:
    return _STATUS_BY_EXIT_CODE.get(exit_code, OTHER)


# --- the work directory ----------------------------------------------------------------

def prepare_work_dir() -> None:
    """The mutmut project mirror: its config and links to the real sources."""
    WORK_DIR.mkdir(exist_ok=True)
    (WORK_DIR / "setup.cfg").write_text(MUTMUT_CONFIG, encoding="utf-8")
    for name in ("lifefish_addon", "tests", "presets", "benchmarks", "scripts"):
        link = WORK_DIR / name
        if not link.is_symlink():
            link.symlink_to(REPO_ROOT / name, target_is_directory=True)
    # mutmut copies tests/ over the old copy; start clean so a deleted test
    # does not linger in the mutants tree.
    shutil.rmtree(MUTANTS_DIR / "tests", ignore_errors=True)


def inputs_fingerprint() -> str:
    digest = hashlib.sha256()
    for pattern in INPUT_GLOBS:
        for path in sorted(REPO_ROOT.glob(pattern)):
            digest.update(str(path.relative_to(REPO_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def load_state() -> dict:
    try:
        return json.loads(STATE_FILE.read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return {"modules": {}, "stats_inputs": None}


def save_state(state: dict) -> None:
    STATE_FILE.write_text(json.dumps(state, indent=1, sort_keys=True), encoding="utf-8")


# --- mutmut's records ----------------------------------------------------------------------

def meta_path(module: str) -> Path:
    return MUTANTS_DIR / CORE / f"{module}.py.meta"


def read_meta(module: str) -> dict:
    try:
        return json.loads(meta_path(module).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {"exit_code_by_key": {}, "hash_by_function_name": {}}


def all_function_hashes() -> dict[str, dict[str, str]]:
    return {str(path): json.loads(path.read_text(encoding="utf-8")).get("hash_by_function_name", {})
            for path in sorted((MUTANTS_DIR / CORE).rglob("*.py.meta"))}


def function_of(mutant: str) -> str:
    """The mangled function name of a mutant (``x_f`` or ``xǁClassǁmethod``)."""
    return mutant.partition("__mutmut_")[0].rpartition(".")[2]


def generate_mutants(jobs: int) -> None:
    """Write the mutated copy of every changed core file (mutmut's own step;
    mutmut resets the verdicts of functions whose source changed)."""
    from mutmut.__main__ import create_mutants  # noqa: PLC0415  (needs cwd = WORK_DIR)
    with contextlib.redirect_stdout(io.StringIO()):   # it prints every file's path
        create_mutants(jobs)


def core_modules() -> list[str]:
    core = REPO_ROOT / CORE
    return sorted(path.relative_to(core).with_suffix("").as_posix()
                  for path in core.rglob("*.py") if "__pycache__" not in path.parts)


# --- equivalent mutants ------------------------------------------------------------------

@dataclass
class Equivalent:
    line: int
    mutant: str
    function_hash: str
    why: str


def read_equivalents() -> list[Equivalent]:
    """The entries of the equivalent-mutant file; a malformed line is an error."""
    if not EQUIVALENT_FILE.exists():
        return []
    entries = []
    for number, text in enumerate(EQUIVALENT_FILE.read_text(encoding="utf-8").splitlines(), 1):
        text = text.strip()
        if not text or text.startswith("#"):
            continue
        parts = text.split(None, 2)
        if (len(parts) < 3 or "__mutmut_" not in parts[0]
                or not re.fullmatch(r"[0-9a-f]{12}", parts[1])):
            sys.exit(f"mutation: error: {EQUIVALENT_FILE.relative_to(REPO_ROOT)} line "
                     f"{number}: expected '<mutant name> <12-hex function hash> <why>', "
                     f"got {text!r}")
        entries.append(Equivalent(number, parts[0], parts[1], parts[2]))
    return entries


# --- the run -----------------------------------------------------------------------------

def mutants_to_test(module: str, retest_not_killed: bool, fresh: bool) -> list[str]:
    verdicts = read_meta(module)["exit_code_by_key"]
    return sorted(name for name, code in verdicts.items()
                  if fresh or code is None
                  or (retest_not_killed and status_of(code) not in (KILLED, TIMEOUT)))


def tests_within_budget(tests, duration_by_test: dict[str, float],
                        budget_s: float) -> set[str]:
    """The fastest of ``tests`` whose durations add up to at most ``budget_s``
    (at least the fastest one); all of them when the budget is 0."""
    ordered = sorted(tests, key=lambda test: (duration_by_test.get(test, 0.0), test))
    if budget_s <= 0 or not ordered:
        return set(ordered)
    chosen, total = [], 0.0
    for test in ordered:
        total += duration_by_test.get(test, 0.0)
        if chosen and total > budget_s:
            break
        chosen.append(test)
    return set(chosen)


def mutmut_run_with_budget(budget_s: float, arguments: list[str]) -> int:
    """``mutmut run ARGUMENTS`` in this process, each function's tests cut to
    the budget once mutmut has its test-to-function map (the map it saves
    stays whole)."""
    import mutmut.__main__ as mutmut_main  # noqa: PLC0415  (needs cwd = WORK_DIR)
    collect = mutmut_main.collect_or_load_stats

    def collect_then_cut(*args, **kwargs):
        collect(*args, **kwargs)
        state = mutmut_main.state()
        for name, tests in state.tests_by_mangled_function_name.items():
            state.tests_by_mangled_function_name[name] = tests_within_budget(
                tests, state.duration_by_test, budget_s)

    mutmut_main.collect_or_load_stats = collect_then_cut
    try:
        mutmut_main.cli(["run", *arguments], standalone_mode=False)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    return 0


def run_mutmut(names: list[str], jobs: int, budget_s: float, log_path: Path) -> int:
    """``mutmut run`` on exactly these mutants within the test budget; its
    output goes to the log, a progress line to stdout every minute."""
    command = [sys.executable, str(Path(__file__).resolve()), "_mutmut_run", str(budget_s),
               "--max-children", str(jobs), *names]
    started = last_print = time.monotonic()
    latest = ""
    with open(log_path, "w", encoding="utf-8") as log:
        # Text mode reads mutmut's carriage-return progress updates as lines.
        process = subprocess.Popen(command, cwd=WORK_DIR, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, errors="replace",
                                   env={**os.environ, "PYTHONUNBUFFERED": "1",
                                        "LIFEFISH_SKIP_SLOW": "1"})
        for line in process.stdout:
            log.write(line)
            match = re.search(r"(\d+/\d+)\s+(.*)", line)
            if match:
                latest = f"{match.group(1)} {match.group(2).strip()}"
            if latest and time.monotonic() - last_print > 60:
                print(f"  ... {time.monotonic() - started:.0f} s; mutmut, all core mutants: "
                      f"{latest}", flush=True)
                last_print = time.monotonic()
        return process.wait()


@dataclass
class ModuleReport:
    module: str
    counts: dict[str, int] = field(default_factory=dict)
    equivalent: int = 0
    made: int = 0

    @property
    def score(self) -> float | None:
        """Over the mutants tested so far (all of them once the run is complete)."""
        judged = self.made - self.equivalent - self.counts.get(NOT_CHECKED, 0)
        killed = self.counts.get(KILLED, 0) + self.counts.get(TIMEOUT, 0)
        return killed / judged if judged > 0 else None


def report(modules: list[str], equivalents: list[Equivalent], show_survivors: bool
           ) -> list[str]:
    """Print the table; return problems with the equivalent file."""
    by_name = {entry.mutant: entry for entry in equivalents}
    problems = []
    rows = []
    survivors = []
    for module in modules:
        meta = read_meta(module)
        hashes = meta.get("hash_by_function_name", {})
        row = ModuleReport(module, made=len(meta["exit_code_by_key"]))
        for name, code in sorted(meta["exit_code_by_key"].items()):
            status = status_of(code)
            entry = by_name.get(name)
            if entry is not None:
                current = hashes.get(function_of(name))
                if current != entry.function_hash:
                    problems.append(f"line {entry.line}: {name}: the function changed "
                                    f"(hash {current}, entry {entry.function_hash}); "
                                    f"check the claim again")
                elif status in (KILLED, TIMEOUT):
                    problems.append(f"line {entry.line}: {name} is listed as equivalent "
                                    f"but the tests kill it")
                elif status == SURVIVED:
                    row.equivalent += 1
                    continue
            row.counts[status] = row.counts.get(status, 0) + 1
            if status in (SURVIVED, NO_TESTS):
                survivors.append((name, hashes.get(function_of(name)), status))
        rows.append(row)
    known = {name for module in modules for name in read_meta(module)["exit_code_by_key"]}
    prefixes = tuple(f"{CORE.as_posix().replace('/', '.')}.{module.replace('/', '.')}."
                     for module in modules)
    for entry in equivalents:
        if entry.mutant.startswith(prefixes) and entry.mutant not in known:
            problems.append(f"line {entry.line}: {entry.mutant} is no mutant of today's code")

    header = (f"{'module':<16} {'mutants':>7} {'killed':>7} {'timeout':>7} {'survived':>8} "
              f"{'no tests':>8} {'other':>6} {'not checked':>11} {'equivalent':>10} "
              f"{'score':>7}")
    print(header)
    print("-" * len(header))
    for row in rows:
        score = "-" if row.score is None else f"{100 * row.score:.1f}%"
        if row.counts.get(NOT_CHECKED, 0):
            score += "*"
        print(f"{row.module:<16} {row.made:>7} {row.counts.get(KILLED, 0):>7} "
              f"{row.counts.get(TIMEOUT, 0):>7} {row.counts.get(SURVIVED, 0):>8} "
              f"{row.counts.get(NO_TESTS, 0):>8} {row.counts.get(OTHER, 0):>6} "
              f"{row.counts.get(NOT_CHECKED, 0):>11} {row.equivalent:>10} {score:>7}")
    print("score = (killed + timeout) / (mutants - equivalent); * over the mutants tested "
          "so far; 'no tests': no core test calls the function; 'other': crashed or "
          "interrupted")
    if show_survivors and survivors:
        print(f"\nsurviving mutants ({len(survivors)}): name, function hash "
              f"(see one with: scripts/mutation show NAME)")
        for name, function_hash, status in survivors:
            print(f"  {name} {function_hash}" + ("  (no tests)" if status == NO_TESTS else ""))
    return problems


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="scripts/mutation",
        description="Mutation testing of lifefish_addon/core against tests/core (mutmut), "
                    "per module, cached in .mutation/.",
        epilog="Also: 'scripts/mutation show MUTANT' prints one mutant's diff.")
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help="modules of lifefish_addon/core to test, e.g. rotations or "
                             "random_streams; 'all' for every module (default: the model "
                             f"modules {' '.join(DEFAULT_MODULES)})")
    parser.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 2,
                        help="mutants tested at once (default: the number of cores)")
    parser.add_argument("--budget", type=float, default=TEST_BUDGET_S, metavar="S",
                        help="seconds of (clean) test time each mutant is judged by: "
                             "the fastest tests that call its function (default "
                             f"{TEST_BUDGET_S:g}; 0: every test, hours for the model)")
    parser.add_argument("--fresh", action="store_true",
                        help="retest every mutant of the modules, killed ones included")
    parser.add_argument("--survivors", action="store_true",
                        help="list the surviving mutants with their function hashes")
    parser.add_argument("--report", action="store_true",
                        help="only print the table from the cached results; test nothing")
    return parser.parse_args(argv)


def selected_modules(requested: list[str]) -> list[str]:
    available = core_modules()
    if not requested:
        requested = list(DEFAULT_MODULES)
    if requested == ["all"]:
        return [module for module in available if module != "__init__"]
    chosen = []
    for name in requested:
        module = name.removesuffix(".py")
        if module not in available:
            sys.exit(f"mutation: error: no module '{name}' in lifefish_addon/core "
                     f"(modules: {', '.join(available)})")
        chosen.append(module)
    return chosen


def main(argv: list[str]) -> int:
    if argv[:1] == ["_mutmut_run"]:         # run_mutmut's child, in WORK_DIR
        return mutmut_run_with_budget(float(argv[1]), argv[2:])
    if argv[:1] == ["show"]:
        if len(argv) != 2:
            sys.exit("usage: scripts/mutation show MUTANT")
        return subprocess.call([str(Path(sys.executable).with_name("mutmut")), "show",
                                argv[1]], cwd=WORK_DIR)
    args = parse_arguments(argv)
    if args.jobs < 1:
        sys.exit("mutation: error: --jobs must be at least 1")
    if args.budget < 0:
        sys.exit("mutation: error: --budget must be 0 (every test) or more seconds")
    modules = selected_modules(args.modules)
    equivalents = read_equivalents()
    started = time.monotonic()
    unchecked = 0
    if not args.report:
        prepare_work_dir()
        os.chdir(WORK_DIR)
        state = load_state()
        inputs = inputs_fingerprint()
        # A mutant that survived one budget may die with a larger one.
        tested_with = f"{inputs} budget {args.budget:g}"
        hashes_before = all_function_hashes()
        generate_mutants(args.jobs)
        if all_function_hashes() != hashes_before or state["stats_inputs"] != inputs:
            # New or changed functions, or changed tests: mutmut's map of which
            # tests call which function is recollected (about a test run's time).
            (MUTANTS_DIR / "mutmut-stats.json").unlink(missing_ok=True)
        names = []
        for module in modules:
            retest = state["modules"].get(module) != tested_with
            names += mutants_to_test(module, retest, args.fresh)
        print(f"mutation: {len(names)} mutants to test in {', '.join(modules)} "
              f"({args.jobs} at once; log: {(WORK_DIR / 'run.log').relative_to(REPO_ROOT)})",
              flush=True)
        status = (run_mutmut(names, args.jobs, args.budget, WORK_DIR / "run.log")
                  if names else 0)
        if status != 0:
            print(f"mutation: error: mutmut exited with {status}; see .mutation/run.log")
            return status
        state["stats_inputs"] = inputs
        for module in modules:
            state["modules"][module] = tested_with
        save_state(state)
        unchecked = sum(1 for module in modules
                        for code in read_meta(module)["exit_code_by_key"].values()
                        if code is None)
        print(f"mutation: {len(names) - unchecked} of {len(names)} mutants tested in "
              f"{time.monotonic() - started:.0f} s"
              + (f"; {unchecked} not checked (interrupted): run again to go on"
                 if unchecked else "") + "\n")
    problems = report(modules, equivalents, args.survivors)
    for problem in problems:
        print(f"mutation: {EQUIVALENT_FILE.relative_to(REPO_ROOT)} {problem}")
    return 1 if problems or (not args.report and unchecked) else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
