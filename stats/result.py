"""The result type shared by every estimator in `stats`."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Estimate:
    """Point estimate and interval for a rare probability.

    Attributes
    ----------
    p_edge : float
        Point estimate of the probability.
    ci : tuple of float
        ``(lo, hi)`` confidence interval (or confidence-sequence value at
        the stopping time).
    confidence : float
        Nominal coverage, in (0, 1).
    tosses : int
        Number of draws used (for inverse sampling: up to the r-th hit).
    edges : int
        Number of hits among ``tosses``.
    method : str
        ``"sequential"``, ``"inverse"``, ``"plain"``, ``"naive"`` or
        ``"importance"``.
    seconds : float
        Wall-clock seconds spent (the only field that is not a function of
        the seed and the parameters).
    batches : int
        Number of batches drawn.
    stopped : str
        Why sampling stopped: ``"precision"``, ``"edges"``,
        ``"max_tosses"`` or ``"fixed"``.
    ess : float or None
        Effective sample size (importance sampling only).
    variance_reduction : float or None
        Measured variance reduction, where one was measured honestly.
    extra : dict
        Method-specific details (JSON-friendly values).
    """

    p_edge: float
    ci: tuple[float, float]
    confidence: float
    tosses: int
    edges: int
    method: str
    seconds: float
    batches: int
    stopped: str
    ess: float | None = None
    variance_reduction: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def rel_half_width(self) -> float:
        """Relative half-width ``(hi - lo) / (2 p_edge)``; inf when p_edge is 0."""
        lo, hi = self.ci
        return (hi - lo) / (2 * self.p_edge) if self.p_edge > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict: tuples become lists, numpy scalars Python numbers.

        Returns
        -------
        dict
            All fields, ready for ``json.dumps``.
        """
        return _jsonable(dataclasses.asdict(self))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
