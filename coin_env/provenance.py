"""Provenance of a run: versions, git commit, executor, times, kernel fingerprint."""

from __future__ import annotations

import datetime as _dt
import hashlib
import platform
import subprocess
from pathlib import Path
from typing import Any

_PHYSICS = Path(__file__).resolve().parent / "physics"


def kernel_fingerprint() -> str:
    """SHA-256 (hex, 16 digits) of the sources of ``coin_env/physics/*.py``, names included.

    Any edit to the physics changes it; a checkpoint refuses to resume across one.
    """
    h = hashlib.sha256()
    for path in sorted(_PHYSICS.glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def git_commit(cwd: str | Path | None = None) -> str | None:
    """``git rev-parse HEAD`` of the package's checkout, or None (no git, not a repo)."""
    try:
        res = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).resolve().parent,
                             capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return (res.stdout.strip() or None) if res.returncode == 0 else None


def _version(module: str) -> str | None:
    try:
        mod = __import__(module)
    except ImportError:
        return None
    return getattr(mod, "__version__", None)


def _iso(t: Any) -> str | None:
    if t is None:
        return None
    if isinstance(t, (int, float)):
        t = _dt.datetime.fromtimestamp(t, tz=_dt.timezone.utc)
    if isinstance(t, _dt.datetime):
        if t.tzinfo is None:
            t = t.astimezone()
        return t.isoformat()
    return str(t)


def provenance(params: dict, seed: Any, executor_desc: dict, started: Any, ended: Any) -> dict:
    """What produced a result, JSON-friendly.

    Parameters
    ----------
    params : dict
        The run's parameters (method, scene dict, ...).
    seed : int or sequence of int
        Root seed.
    executor_desc : dict
        ``Executor.describe()``: kind, workers, ...
    started, ended : datetime or float (POSIX seconds) or None
        Wall-clock start and end.

    Returns
    -------
    dict
        ``package``, ``version``, ``git_commit``, ``kernel_fingerprint``,
        ``python``, ``numpy``, ``numba``, ``scipy``, ``dask`` (None when not
        installed), ``executor``, ``workers``, ``params``, ``seed``,
        ``started``, ``ended`` (ISO 8601).
    """
    from . import __version__
    from stats.checkpoint import seed_json
    return {
        "package": "coin-edge", "version": __version__, "git_commit": git_commit(),
        "kernel_fingerprint": kernel_fingerprint(), "python": platform.python_version(),
        "numpy": _version("numpy"), "numba": _version("numba"), "scipy": _version("scipy"),
        "dask": _version("dask") if executor_desc.get("kind") == "dask" else None,
        "executor": dict(executor_desc), "workers": executor_desc.get("workers"),
        "params": params, "seed": seed_json(seed), "started": _iso(started), "ended": _iso(ended),
    }
