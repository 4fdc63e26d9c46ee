"""Comparing two metrics.json files of the same trajectory, for the CLI tests."""

import json
import math
from pathlib import Path

METRICS_REL_TOLERANCE = 1e-9
"""Relative tolerance between two analyses of the same trajectory (their
floats may differ in the last bits from run to run)."""


def _flat(value, prefix=""):
    """{"a.b[0]": leaf} for every leaf of nested dicts and lists."""
    if isinstance(value, dict):
        return {key: leaf for name, item in value.items()
                for key, leaf in _flat(item, f"{prefix}.{name}").items()}
    if isinstance(value, list):
        return {key: leaf for index, item in enumerate(value)
                for key, leaf in _flat(item, f"{prefix}[{index}]").items()}
    return {prefix: value}


def assert_same_metrics(path_a: Path, path_b: Path) -> None:
    """Same keys, equal strings/None/bools, floats within METRICS_REL_TOLERANCE."""
    a = _flat(json.loads(Path(path_a).read_text()))
    b = _flat(json.loads(Path(path_b).read_text()))
    assert a.keys() == b.keys()
    for key, value in a.items():
        other = b[key]
        if isinstance(value, float) or isinstance(other, float):
            assert math.isclose(value, other, rel_tol=METRICS_REL_TOLERANCE,
                                abs_tol=1e-12), (key, value, other)
        else:
            assert value == other, (key, value, other)
