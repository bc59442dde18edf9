"""The Murray-Teare coin model (Phys. Rev. E 48, 2547 (1993)), numpy + numba only.

Units: g = 1, m = 1, half-diagonal of the cross-section = 1.
"""

import hashlib as _hashlib
from pathlib import Path as _Path


def _purge_stale_jit_cache(here: _Path | None = None) -> None:
    """Drop numba's on-disk cache of this package when any of its sources changed.

    numba (``cache=True``) checks only the source file of each cached function, not the
    files of the functions it inlined: after an edit to ``flight.py`` or ``impact.py`` the
    cached ``kernel.py`` code would be stale (and can crash on a changed state layout). A
    stamp of all the sources' hash guards the whole cache. Read-only installs skip this.
    """
    here = _Path(__file__).resolve().parent if here is None else here
    digest = _hashlib.sha256(b"".join(p.read_bytes() for p in sorted(here.glob("*.py")))).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "coin_env_jit.stamp"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        cache.mkdir(exist_ok=True)
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass


_purge_stale_jit_cache()

from .codes import Event, Outcome
from .params import Coin, Launch, Numerics, beta_from_dimensions
from .simulate import BatchResult, Trajectory, run_batch, trajectory

__all__ = ["Coin", "Launch", "Numerics", "Outcome", "Event", "BatchResult", "Trajectory",
           "run_batch", "trajectory", "beta_from_dimensions"]
