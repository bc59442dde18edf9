"""Input validation shared by the estimators (ValueError naming the parameter)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def check_open_unit(name: str, value: Any) -> float:
    """Return ``value`` as float, raising ValueError unless it lies in (0, 1)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in (0, 1), got {value!r}") from None
    if not 0.0 < v < 1.0:
        raise ValueError(f"{name} must be in (0, 1), got {value!r}")
    return v


def check_positive(name: str, value: Any) -> float:
    """Return ``value`` as float, raising ValueError unless finite and > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (v > 0.0 and math.isfinite(v)):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def check_int(name: str, value: Any, minimum: int) -> int:
    """Return ``value`` as int, raising ValueError unless an integer >= minimum."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)


def as_hits(out: np.ndarray) -> np.ndarray:
    """Bernoulli sampler output as a bool array (accepts bool or 0/1 ints)."""
    if out.ndim != 1:
        raise ValueError(f"sampler must return a 1-d array, got shape {out.shape}")
    if out.dtype == bool:
        return out
    hits = out.astype(bool)
    if not np.array_equal(hits, out):
        raise ValueError("sampler must return booleans (or 0/1 values)")
    return hits
