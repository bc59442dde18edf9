"""numba's on-disk cache of the kernel (``cache=True``): a purge when any physics source
changed, and a cross-process lock held while a compiled function is first loaded or built.

Two numba cache limitations make these necessary (numba 0.68):

* The cache checks only the source file of each cached function, not the files of the
  functions it inlined: after an edit to ``flight.py`` or ``impact.py`` a cached
  ``kernel.py`` specialisation would be stale (and can crash on a changed state layout).
  ``purge_stale`` keeps a stamp of all the sources' hash and drops the cache when it changes.
* Processes that compile different specialisations of one function at the same time can
  write mismatched index and data files (numba issue #10128), and a later load segfaults.
  ``compile_lock`` serialises first loads and compilations across processes (``fcntl``
  locks; on platforms without them it is a no-op).
* numba picks the first cache directory it can write (``NUMBA_CACHE_DIR`` if set, the
  package's ``__pycache__``, then the user-wide cache under ``$XDG_CACHE_HOME`` or
  ``~/.cache/numba``), so the purge covers every one of them (``cache_dirs``), not only
  ``__pycache__``. Where none is writable (a read-only install with no writable HOME) numba
  refuses to decorate a ``cache=True`` function at all; ``purge_stale`` then points numba at
  a per-user directory under the system temp dir, with one warning.
"""

import hashlib
import os
import tempfile
import threading
import warnings
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).resolve().parent
CACHE = HERE / "__pycache__"      # the cache numba writes to; purge_stale sets the one in use
_STAMP = "coin_env_jit.stamp"


def _probe(py_file: Path):
    """A function and a file of this package, as numba's locators take them."""
    return _probe, str(py_file)


def cache_dirs(here: Path = HERE) -> tuple[list[Path], Path | None]:
    """Every directory numba may cache the functions of ``here``'s modules in, and the one it uses.

    Mirrors numba's own search (``numba.core.caching._CacheImpl``: the user-provided
    ``NUMBA_CACHE_DIR``, the in-tree ``__pycache__``, the user-wide cache), first writable wins.

    Returns
    -------
    (candidates, active) : (list of Path, Path or None)
        ``active`` is None when numba finds no writable directory.
    """
    from numba.core import caching, config
    fn, py_file = _probe(here / "kernel.py")
    classes = [caching.InTreeCacheLocator, caching.UserWideCacheLocator]
    if config.CACHE_DIR:
        classes.insert(0, caching.UserProvidedCacheLocator)
    candidates = [Path(cls(fn, py_file).get_cache_path()) for cls in classes]
    active = None
    for cls in classes:                       # numba's from_function, without its file check
        loc = _writable(cls(fn, py_file))
        if loc is not None:
            active = Path(loc.get_cache_path())
            break
    return candidates, active


def _writable(loc):
    try:
        loc.ensure_cache_path()
    except OSError:
        return None
    return loc


def _temp_cache() -> None:
    """``NUMBA_CACHE_DIR`` for an install whose own and user cache are read-only (one warning)."""
    from numba.core import config
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    tmp = Path(tempfile.gettempdir()) / f"coin-edge-numba-{uid}"
    try:
        tmp.mkdir(mode=0o700, exist_ok=True)
        tempfile.TemporaryFile(dir=tmp).close()
    except OSError as err:
        raise ImportError(f"coin_env: no writable directory for numba's cache (the package, the user "
                          f"cache and {tmp} are read-only: {err}); set NUMBA_CACHE_DIR to a writable "
                          f"directory") from None
    config.CACHE_DIR = str(tmp)
    os.environ["NUMBA_CACHE_DIR"] = str(tmp)        # worker processes inherit it: no second warning
    warnings.warn(f"coin_env: neither the package directory nor the user cache is writable; numba's "
                  f"compiled kernels are cached in {tmp} (set NUMBA_CACHE_DIR to choose another)",
                  RuntimeWarning, stacklevel=3)


def _digest(here: Path) -> str:
    return hashlib.sha256(b"".join(p.read_bytes() for p in sorted(here.glob("*.py")))).hexdigest()


def _purge(cache: Path, digest: str) -> None:
    stamp = cache / _STAMP
    try:
        if not cache.is_dir() or (stamp.exists() and stamp.read_text() == digest):
            return
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass                         # a directory we cannot write is one numba cannot write either


def purge_stale(here: Path = HERE) -> Path:
    """Drop numba's cache of ``here``'s functions, wherever numba keeps it, when any source changed.

    Every candidate directory of :func:`cache_dirs` is checked, not only the one in use, so a
    later change of ``NUMBA_CACHE_DIR`` or of the install's writability never loads a kernel
    compiled from older sources. With no writable candidate, numba is pointed at a temp
    cache (:func:`_temp_cache`).

    Returns
    -------
    Path
        The cache directory numba uses (also stored in :data:`CACHE` for ``here = HERE``).
    """
    global CACHE
    candidates, active = cache_dirs(here)
    if active is None:
        _temp_cache()                         # sets NUMBA_CACHE_DIR: numba's first choice
        candidates, active = cache_dirs(here)
    digest = _digest(here)
    for cache in dict.fromkeys(candidates):
        _purge(cache, digest)
    if here == HERE:
        CACHE = active
    return active



_HELD = threading.local()      # compile_lock's depth in this thread


@contextmanager
def compile_lock():
    """Exclusive lock on ``coin_env_jit.lock`` in the cache in use (shared by all processes).

    Re-entrant within a thread (``first_call`` around a call that takes the lock again, as
    ``literal_entry`` does): a second ``flock`` on a new descriptor would wait for the first.
    """
    depth = getattr(_HELD, "depth", 0)
    if depth:
        _HELD.depth = depth + 1
        try:
            yield
        finally:
            _HELD.depth = depth
        return
    try:
        import fcntl
        CACHE.mkdir(exist_ok=True)
        f = open(CACHE / "coin_env_jit.lock", "a")
    except (ImportError, OSError):
        yield
        return
    try:
        fcntl.flock(f, fcntl.LOCK_EX)
        _HELD.depth = 1
        yield
    finally:
        _HELD.depth = 0
        fcntl.flock(f, fcntl.LOCK_UN)
        f.close()


_LOADED: set = set()


def first_call(key, fn, *args):
    """``fn(*args)``; the first call per ``key`` in this process holds ``compile_lock``."""
    if key in _LOADED:
        return fn(*args)
    with compile_lock():
        out = fn(*args)
    _LOADED.add(key)
    return out


_ENTRIES: dict = {}


def literal_entry(dispatcher, args, flags):
    """The compiled specialisation of ``dispatcher`` for ``args`` and literal ``flags``
    (its last parameters, forced with ``numba.literally``), loaded once per process.

    Calling a ``literally`` kernel from Python re-runs the failing non-literal typing
    on every call (~15 ms); compiling the literal signature once (from the disk
    cache when present) and calling its entry point avoids that. Python calls the
    parallel batch kernels only this way, never through a cached compiled wrapper:
    a cached function that calls a parallel one can segfault when it is loaded in a
    later process (numba issue #8578; here: ``kernel.toss_batch`` compiled as a wrapper
    of a ``toss_batch_fx`` loaded from the cache crashed every later process that
    loaded it; tests/physics/test_jit_cache.py).
    """
    import numba
    from numba import types

    key = (dispatcher, tuple(numba.typeof(a) for a in args), flags)   # the object: unique
    entry = _ENTRIES.get(key)
    if entry is None:
        sig = key[1] + tuple(types.literal(int(f)) for f in flags)
        with compile_lock():
            dispatcher.compile(sig)
        entry = dispatcher.overloads[sig].entry_point
        _ENTRIES[key] = entry
    return entry
