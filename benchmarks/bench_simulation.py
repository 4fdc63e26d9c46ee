"""Simulation speed: fish-steps per second for N = 1, 10, 100, 1000 fish.

Run: python benchmarks/bench_simulation.py [--seconds S]
Prints one table measured in this run, and the cost of a step at each N
relative to N = 1 (a flat cost per step means the work is vectorised).
Not a test: the target (at least 1,000,000 fish-steps/s at N = 1000 on a
2-core machine) is judged from the printed figures.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lifefish_addon.core.parameters import FishParameters  # noqa: E402
from lifefish_addon.core.random_streams import fish_seeds  # noqa: E402
from lifefish_addon.core.simulation import DEFAULT_TIME_STEP_S, Simulation  # noqa: E402
from lifefish_addon.core.tank import Tank  # noqa: E402


def measure(fish_count: int, seconds: float) -> tuple[float, int]:
    """Best of three runs: (wall seconds, internal steps)."""
    best = float("inf")
    for _ in range(3):
        simulation = Simulation([FishParameters()] * fish_count,
                                fish_seeds(1, fish_count), Tank(), seconds, 24)
        start = time.perf_counter()
        simulation.result()
        best = min(best, time.perf_counter() - start)
    return best, int(round(seconds / DEFAULT_TIME_STEP_S))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="simulated seconds per run (default 20)")
    arguments = parser.parse_args()
    print(f"# {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}, {arguments.seconds:g} s simulated, "
          f"best of 3")
    print(f"{'fish':>6} {'steps':>7} {'seconds':>8} {'fish-steps/s':>14} "
          f"{'us/step':>8} {'step cost vs N=1':>17}")
    base_step = None
    for count in (1, 10, 100, 1000):
        elapsed, steps = measure(count, arguments.seconds)
        per_step = elapsed / steps
        base_step = base_step or per_step
        print(f"{count:>6} {steps:>7} {elapsed:>8.3f} {count * steps / elapsed:>14,.0f} "
              f"{per_step * 1e6:>8.1f} {per_step / base_step:>16.2f}x")


if __name__ == "__main__":
    main()
