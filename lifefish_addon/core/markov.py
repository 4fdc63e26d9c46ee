"""Stage 1 of the two-stage model (3.2): Markov selection of motion modules."""

from __future__ import annotations

import numpy as np


def cumulative_rows(matrices: np.ndarray) -> np.ndarray:
    """Row-wise cumulative sums with the last column forced to exactly 1.

    ``matrices`` has shape (..., 4, 4) for transition matrices or (..., 4)
    for initial distributions.
    """
    cumulative = np.cumsum(np.asarray(matrices, dtype=float), axis=-1)
    cumulative[..., -1] = 1.0
    return cumulative


def select_next(cumulative_row: np.ndarray, uniform_draw: np.ndarray
                ) -> np.ndarray:
    """The next module for each fish from its row's cumulative probabilities.

    ``cumulative_row`` is (K, 4), ``uniform_draw`` (K,) in [0, 1). Module j is
    chosen with probability p_j: the first j whose cumulative sum exceeds u.
    """
    return np.sum(uniform_draw[:, None] >= cumulative_row[:, :-1], axis=1)
