"""Simulation speed: fish-steps per second for N = 1, 10, 100, 1000 fish, short and long runs.

Run: .venvs/core/bin/python benchmarks/bench_simulation.py [--quick] [--seconds S ...]
     .venvs/core/bin/python benchmarks/bench_simulation.py --schools [--seconds S]

Prints one table measured in this run. For each run length (default 20 s
and 120 s of simulated time at 24 fps) and fish count: the time of
``Simulation.advance`` to the end ("stepping"), the time of
``Simulation.result()`` that assembles the sampled output ("output"), the
fish-steps per second of stepping alone and of the whole run, the cost of a
step relative to one fish, and the peak memory. Each case runs in a fresh
process (best of three runs), so its peak resident set (Linux VmHWM) is its
own; the tracemalloc peak of Python/numpy allocations comes from one more,
untimed run in that process. A machine gauge, a fixed numpy workload of
small-array calls timed at the start and the end, tells how fast the shared
machine was during the run.

Fish-steps are counted at the fixed reference step of 1/120 s whatever the
core's internal integration does, so the figures stay comparable when it
changes: a 20-s run is 2,400 steps a fish. Only the public API is used
(``Simulation(...)``, ``advance``, ``result``). Not a test: the targets
(issue 15: at least 4,000,000 fish-steps/s at N = 1000) are judged from the
figures.

``--schools`` (issue 11) runs schools instead: N = 100, 1,000 and 10,000
neon tetras (the preset: attraction, alignment, speed gain and personal
space on), 20 s by default, in a tank of the default tank's proportions
whose volume grows with N so that the fish are as dense as 30 in the
default tank (each fish has as many neighbours at every N: the work and the
memory of a neighbour search on a grid grow with N, an N x N matrix's with
N^2). It prints the same columns, the peak memory per fish, and the target:
at least 1,000,000 fish-steps/s at N = 1000.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT))

from lifefish_addon.core import presets  # noqa: E402
from lifefish_addon.core import simulation as core_simulation  # noqa: E402
from lifefish_addon.core.parameters import FishParameters  # noqa: E402
from lifefish_addon.core.random_streams import fish_seeds  # noqa: E402
from lifefish_addon.core.simulation import Simulation  # noqa: E402
from lifefish_addon.core.tank import Tank  # noqa: E402

REFERENCE_STEP_S = 1.0 / 120.0
"""The step fish-steps are counted at (the integration step of the first
core), fixed so that figures compare across changes to the integration: the
core now moves its fish in closed form between 20 Hz control ticks."""
FPS = 24
FISH_COUNTS = (1, 10, 100, 1000)
RUN_SECONDS = (20.0, 120.0)
REPEATS = 3
TARGET_FISH_STEPS_PER_S = 4_000_000
"""Issue 15: at N = 1000, stepping and output together."""
SCHOOL_COUNTS = (100, 1000, 10000)
SCHOOL_SECONDS = 20.0
SCHOOL_PRESET = "neon_tetra"
SCHOOL_DENSITY_FISH = 30
"""A school's tank holds this many fish per default tank volume."""
TARGET_SCHOOL_FISH_STEPS_PER_S = 1_000_000
"""Issue 11: schooling at N = 1000, stepping and output together."""


def new_simulation(fish_count: int, seconds: float, school: bool = False) -> Simulation:
    if not school:
        return Simulation([FishParameters()] * fish_count, fish_seeds(1, fish_count),
                          Tank(), seconds, FPS)
    scale = (fish_count / SCHOOL_DENSITY_FISH) ** (1.0 / 3.0)
    tank = Tank(size_m=tuple(scale * side for side in Tank().size_m))
    return Simulation([presets.load_preset(SCHOOL_PRESET)] * fish_count,
                      fish_seeds(1, fish_count), tank, seconds, FPS)


def machine_gauge_ms() -> float:
    """The time (ms, best of 5) of a fixed numpy workload like a tick's: 20,000
    small-array calls on 1,000 floats. The machine is shared and its speed
    drifts; the simulation's figures move with this one."""
    import numpy as np  # noqa: PLC0415
    values = np.linspace(0.0, 1.0, 1000)
    best = math.inf
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(4000):
            np.tan(np.exp(values) * values + values)
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


def gauge_line(when: str) -> str:
    return (f"# machine gauge {when}: {machine_gauge_ms():.1f} ms (fixed numpy work of "
            f"small-array calls, best of 5; lower is faster)")


def peak_rss_mib() -> float:
    """This process's peak resident set size (VmHWM), MiB; NaN off Linux."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return math.nan


def measure_case(fish_count: int, seconds: float, repeats: int, school: bool = False
                 ) -> dict:
    """Best of ``repeats`` runs, then one traced run (in this process)."""
    stepping = output = math.inf
    for _ in range(repeats):
        simulation = new_simulation(fish_count, seconds, school)
        start = time.perf_counter()
        simulation.advance(math.inf)
        stepped = time.perf_counter()
        simulation.result()
        finished = time.perf_counter()
        stepping = min(stepping, stepped - start)
        output = min(output, finished - stepped)
    rss = peak_rss_mib()
    tracemalloc.start()
    simulation = new_simulation(fish_count, seconds, school)
    simulation.advance(math.inf)
    simulation.result()
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {"stepping_s": stepping, "output_s": output, "peak_rss_mib": rss,
            "traced_peak_mib": traced_peak / 2 ** 20}


def run_case_in_child(fish_count: int, seconds: float, repeats: int,
                      school: bool = False) -> dict:
    output = subprocess.run(
        [sys.executable, __file__, "--case", str(fish_count), str(seconds), str(repeats)]
        + (["--schools"] if school else []),
        check=True, capture_output=True, text=True, cwd=REPO_ROOT).stdout
    return json.loads(output.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, nargs="+", default=list(RUN_SECONDS),
                        help="simulated seconds of each run length (default 20 120)")
    parser.add_argument("--quick", action="store_true",
                        help="2 and 10 simulated seconds, one run each: a smoke run")
    parser.add_argument("--schools", action="store_true",
                        help=f"schools of {', '.join(f'{n:,}' for n in SCHOOL_COUNTS)} "
                        f"{SCHOOL_PRESET} (issue 11)")
    parser.add_argument("--case", nargs=3, help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.case:
        count, seconds, repeats = arguments.case
        print(json.dumps(measure_case(int(count), float(seconds), int(repeats),
                                      arguments.schools)))
        return 0
    if arguments.schools:
        return schools(arguments.seconds if arguments.seconds != list(RUN_SECONDS)
                       else [SCHOOL_SECONDS])
    lengths = (2.0, 10.0) if arguments.quick else tuple(arguments.seconds)
    repeats = 1 if arguments.quick else REPEATS
    tick = core_simulation.CONTROL_INTERVAL_S
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
          f"; load average {', '.join(f'{v:.2f}' for v in os.getloadavg())} at the start")
    print(f"# {FPS} fps output; best of {repeats}; each case in a fresh process; fish-steps "
          f"counted at 1/{1 / REFERENCE_STEP_S:.0f} s (core's control tick: "
          f"1/{1 / tick:.0f} s)")
    print(gauge_line("at the start"), flush=True)
    print(f"{'sim s':>6} {'fish':>5} {'steps':>6} {'stepping s':>10} {'output s':>9} "
          f"{'output %':>8} {'steps/s stepping':>16} {'steps/s whole':>14} "
          f"{'us/step':>8} {'vs N=1':>7} {'peak RSS':>9} {'traced':>8}")
    whole_at_1000 = {}
    for seconds in lengths:
        steps = int(round(seconds / REFERENCE_STEP_S))
        per_step_one = None
        for count in FISH_COUNTS:
            case = run_case_in_child(count, seconds, repeats)
            stepping, output = case["stepping_s"], case["output_s"]
            per_step = stepping / steps
            per_step_one = per_step_one or per_step
            whole = count * steps / (stepping + output)
            if count == FISH_COUNTS[-1]:
                whole_at_1000[seconds] = whole
            print(f"{seconds:>6g} {count:>5} {steps:>6} {stepping:>10.3f} {output:>9.3f} "
                  f"{100 * output / (stepping + output):>7.1f}% "
                  f"{count * steps / stepping:>16,.0f} {whole:>14,.0f} "
                  f"{per_step * 1e6:>8.1f} {per_step / per_step_one:>6.2f}x "
                  f"{case['peak_rss_mib']:>6.0f} MiB {case['traced_peak_mib']:>4.0f} MiB")
    print("steps/s = fish x steps / seconds; 'whole' includes the output assembly. peak RSS: "
          "the case's process (Python, numpy and the run); traced: tracemalloc's peak of "
          "Python/numpy allocations during one run.")
    for seconds, whole in whole_at_1000.items():
        met = "met" if whole >= TARGET_FISH_STEPS_PER_S else "MISSED"
        print(f"target >= {TARGET_FISH_STEPS_PER_S:,} fish-steps/s at N = "
              f"{FISH_COUNTS[-1]}, {seconds:g}-s run (stepping and output): "
              f"{whole:,.0f} -> {met}")
    print(gauge_line("at the end"))
    print(f"load average {', '.join(f'{v:.2f}' for v in os.getloadavg())} at the end")
    return 0


def schools(lengths) -> int:
    """The schooling runs of issue 11, one run each (the 10,000-fish case
    takes a while)."""
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
          f"; load average {', '.join(f'{v:.2f}' for v in os.getloadavg())} at the start")
    print(f"# schools of {SCHOOL_PRESET}, as dense as {SCHOOL_DENSITY_FISH} in the default "
          f"tank; {FPS} fps output; one run each, in a fresh process; fish-steps counted at "
          f"1/{1 / REFERENCE_STEP_S:.0f} s")
    print(f"{'sim s':>6} {'fish':>6} {'tank x (m)':>10} {'stepping s':>10} {'output s':>9} "
          f"{'steps/s stepping':>16} {'steps/s whole':>14} {'peak RSS':>9} {'traced':>8} "
          f"{'traced/fish':>11}")
    whole_at_1000 = {}
    for seconds in lengths:
        steps = int(round(seconds / REFERENCE_STEP_S))
        for count in SCHOOL_COUNTS:
            case = run_case_in_child(count, seconds, 1, school=True)
            stepping, output = case["stepping_s"], case["output_s"]
            whole = count * steps / (stepping + output)
            if count == 1000:
                whole_at_1000[seconds] = whole
            side = Tank().size_m[0] * (count / SCHOOL_DENSITY_FISH) ** (1.0 / 3.0)
            print(f"{seconds:>6g} {count:>6} {side:>10.2f} {stepping:>10.2f} {output:>9.2f} "
                  f"{count * steps / stepping:>16,.0f} {whole:>14,.0f} "
                  f"{case['peak_rss_mib']:>6.0f} MiB {case['traced_peak_mib']:>4.0f} MiB "
                  f"{1024 * case['traced_peak_mib'] / count:>7.1f} KiB")
    print("traced: tracemalloc's peak of Python/numpy allocations during one run (the "
          "output buffers grow with N x frames); traced/fish: that per fish, flat when "
          "the memory is linear in N.")
    for seconds, whole in whole_at_1000.items():
        met = "met" if whole >= TARGET_SCHOOL_FISH_STEPS_PER_S else "MISSED"
        print(f"target >= {TARGET_SCHOOL_FISH_STEPS_PER_S:,} fish-steps/s schooling at "
              f"N = 1000, {seconds:g}-s run (stepping and output): {whole:,.0f} -> {met}")
    print(f"load average {', '.join(f'{v:.2f}' for v in os.getloadavg())} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
