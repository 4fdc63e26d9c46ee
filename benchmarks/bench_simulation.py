"""Simulation speed: fish-steps per second for N = 1, 10, 100, 1000 fish.

Run: python benchmarks/bench_simulation.py [--seconds S]
Prints one table measured in this run: the time of the internal steps, the
time to assemble the sampled output (quaternions, fish-major arrays), the
fish-steps per second of the whole run, and the cost of a step at each N
relative to N = 1 (a flat cost per step means the work is vectorised).
Not a test: the targets (at least 1,000,000 fish-steps/s at N = 1000 on a
2-core machine, a step cost nearly flat in N) are judged from the figures.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lifefish_addon.core.parameters import FishParameters  # noqa: E402
from lifefish_addon.core.random_streams import fish_seeds  # noqa: E402
from lifefish_addon.core.simulation import DEFAULT_TIME_STEP_S, Simulation  # noqa: E402
from lifefish_addon.core.tank import Tank  # noqa: E402


def measure(fish_count: int, seconds: float) -> tuple[float, float, int]:
    """Best of three runs: (stepping seconds, output seconds, internal steps)."""
    best_steps = best_output = float("inf")
    for _ in range(3):
        simulation = Simulation([FishParameters()] * fish_count,
                                fish_seeds(1, fish_count), Tank(), seconds, 24)
        start = time.perf_counter()
        simulation.advance(math.inf)
        stepped = time.perf_counter()
        simulation.result()
        finished = time.perf_counter()
        best_steps = min(best_steps, stepped - start)
        best_output = min(best_output, finished - stepped)
    return best_steps, best_output, int(round(seconds / DEFAULT_TIME_STEP_S))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="simulated seconds per run (default 20)")
    arguments = parser.parse_args()
    print(f"# {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}, {arguments.seconds:g} s simulated at "
          f"24 fps, best of 3")
    print(f"{'fish':>6} {'steps':>7} {'stepping s':>11} {'output s':>9} "
          f"{'fish-steps/s':>14} {'us/step':>8} {'step cost vs N=1':>17}")
    counts = (1, 10, 100, 1000)
    per_step = {}
    for count in counts:
        stepping, output, steps = measure(count, arguments.seconds)
        per_step[count] = stepping / steps
        throughput = count * steps / (stepping + output)
        print(f"{count:>6} {steps:>7} {stepping:>11.3f} {output:>9.3f} "
              f"{throughput:>14,.0f} {per_step[count] * 1e6:>8.1f} "
              f"{per_step[count] / per_step[1]:>16.2f}x")
    per_fish = (per_step[counts[-1]] - per_step[1]) / (counts[-1] - 1)
    print(f"a step costs {per_step[1] * 1e6:.1f} us for one fish and "
          f"{per_fish * 1e9:.0f} ns more for each further fish")


if __name__ == "__main__":
    main()
