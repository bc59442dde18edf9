import subprocess
import sys

import numpy as np

from coin_env.physics.jitcache import compile_lock, purge_stale


def test_a_source_edit_purges_the_whole_jit_cache(tmp_path):
    (tmp_path / "flight.py").write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = cache / "kernel.toss-1.py311.nbi"
    stale.write_text("old")
    purge_stale(tmp_path)
    assert not stale.exists()                         # no stamp yet: purged
    fresh = cache / "kernel.toss-1.py311.nbc"
    fresh.write_text("new")
    purge_stale(tmp_path)
    assert fresh.exists()                             # sources unchanged: kept
    (tmp_path / "flight.py").write_text("x = 2\n")   # an edit in another file than kernel.py
    purge_stale(tmp_path)
    assert not fresh.exists()


def test_compile_lock_excludes_other_processes():
    # numba issue #10128: concurrent cold compiles can corrupt the cache, so first loads
    # and compilations hold an exclusive cross-process lock
    probe = ("import fcntl, sys\n"
             "from coin_env.physics.jitcache import CACHE\n"
             "f = open(CACHE / 'coin_env_jit.lock', 'a')\n"
             "try:\n    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept BlockingIOError:\n    sys.exit(3)\n")
    with compile_lock():
        held = subprocess.run([sys.executable, "-c", probe]).returncode
    free = subprocess.run([sys.executable, "-c", probe]).returncode
    assert (held, free) == (3, 0)


def _stale_after_edit(tmp_path, cache):
    """Put a compiled-looking file in ``cache``, edit a source, purge: is the file still there?"""
    purge_stale(tmp_path)                             # stamps the current sources
    stale = cache / "kernel.toss-1.py311.nbi"
    stale.write_text("old")
    purge_stale(tmp_path)
    assert stale.exists()                             # unchanged sources: kept
    (tmp_path / "impact.py").write_text("y = 2\n")
    purge_stale(tmp_path)
    return stale.exists()


def test_the_purge_covers_numba_cache_dir(tmp_path, monkeypatch):
    # with NUMBA_CACHE_DIR set numba caches there, not in __pycache__: an edit to impact.py
    # must purge that directory too, or the old kernel runs under the new fingerprint
    from numba.core import config

    from coin_env.physics.jitcache import cache_dirs
    src = tmp_path / "src"
    src.mkdir()
    (src / "impact.py").write_text("y = 1\n")
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "numba-cache"))
    _, active = cache_dirs(src)
    assert active.parent == tmp_path / "numba-cache"
    assert not _stale_after_edit(src, active)


def test_the_purge_covers_the_user_wide_cache(tmp_path, monkeypatch):
    # a read-only package directory makes numba use ~/.cache/numba (XDG_CACHE_HOME); a
    # kernel cached there before an edit must be purged as well
    from numba.core import config

    from coin_env.physics.jitcache import cache_dirs
    src = tmp_path / "src"
    src.mkdir()
    (src / "impact.py").write_text("y = 1\n")
    (src / "__pycache__").write_text("not a directory")   # the in-tree cache is unusable
    monkeypatch.setattr(config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    candidates, active = cache_dirs(src)
    assert active.is_relative_to(tmp_path / "xdg") and active in candidates
    assert not _stale_after_edit(src, active)


def test_read_only_install_without_home_imports_and_runs(tmp_path):
    # numba raises "cannot cache function ...: no locator available" at import when neither
    # the package's __pycache__ nor HOME is writable; the package falls back to a temp cache
    # with one warning. Root ignores file modes, so unwritable directories are simulated by
    # files in their place (mkdir then fails for any user).
    import os
    import shutil
    from pathlib import Path

    import coin_env
    import stats
    pkg = tmp_path / "pkg"
    for mod in (coin_env, stats):
        src = Path(mod.__file__).parent
        shutil.copytree(src, pkg / src.name, ignore=shutil.ignore_patterns("__pycache__"))
    for d in [pkg, *[p for p in pkg.rglob("*") if p.is_dir()]]:
        (d / "__pycache__").write_text("")            # no in-tree cache, no .pyc
    (tmp_path / "home").write_text("")                # HOME/.cache cannot be created
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_CACHE_DIR", "XDG_"))}
    env.update(HOME=str(tmp_path / "home" / "me"), TMPDIR=str(tmp_path / "tmp"),
               PYTHONPATH=str(pkg), PYTHONDONTWRITEBYTECODE="1")
    # seed the temp cache with this checkout's compiled kernel (same sources, so numba loads it
    # instead of compiling for half a minute; a cold cache would only make the test slower)
    import hashlib

    from coin_env.physics import jitcache
    ref = coin_env.run_batch(coin_env.Coin(0.3, 0.4), np.linspace(0.1, 3.0, 20), 30.0).outcomes.sum()
    sub = "physics_" + hashlib.sha1(str(pkg / "coin_env" / "physics").encode()).hexdigest()
    seeded = tmp_path / "tmp" / f"coin-edge-numba-{os.getuid()}" / sub
    shutil.copytree(jitcache.CACHE, seeded, ignore=shutil.ignore_patterns("*.lock"))
    code = ("import numpy as np, coin_env\n"
            "from coin_env.physics import Coin\n"
            "print(coin_env.__file__)\n"
            "print(coin_env.run_batch(Coin(0.3, 0.4), np.linspace(0.1, 3.0, 20), 30.0).outcomes.sum())\n")
    out = subprocess.run([sys.executable, "-W", "always", "-c", code], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(pkg / "coin_env" / "__init__.py"), str(ref)]
    assert out.stderr.count("Warning") == 1 and "numba's compiled kernels are cached in" in out.stderr
    assert list((tmp_path / "tmp").glob("coin-edge-numba-*/physics_*/*.nbi"))


def test_the_batch_loads_from_the_cache_after_a_scene_compiled_its_kernel(tmp_path):
    # numba issue #8578: kernel.toss_batch was a cached compiled wrapper of toss_batch_fx,
    # which calls the parallel batch. Compiled in a process that loaded toss_batch_fx from
    # the cache (a scene's run had compiled it), it segfaulted in every later process that
    # loaded it. Three processes on a fresh cache: the scene kernel's entry point, then
    # run_batch twice (compiling, then loading, whatever it calls); the same outcomes.
    import os
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), NUMBA_NUM_THREADS="1")
    launch = ("import numpy as np\n"
              "from coin_env.physics import Coin, Numerics, kernel\n"
              "from coin_env.physics.params import pack\n"
              "n = 40\n"
              "args = (np.full(n, 30.0), np.zeros(n), np.linspace(0.1, 3.0, n), np.zeros(n),\n"
              "        pack(Coin(0.3, 0.4), Numerics(), with_time=False), Numerics().max_events)\n")
    scene = launch + "print(kernel.toss_batch_fx(*args, 0, 0, 0, 0)[0].tolist())\n"
    batch = launch + "print(kernel.toss_batch(*args)[0].tolist())\n"
    outs = []
    for code in (scene, batch, batch):
        run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=900)
        assert run.returncode == 0, (run.returncode, run.stderr[-2000:])
        outs.append(run.stdout)
    assert outs[0] == outs[1] == outs[2] and outs[0].count(",") == 39


def test_compile_lock_is_reentrant_in_a_thread():
    # first_call holds the lock around kernel.toss_batch, whose literal_entry takes it again:
    # a second flock in the same process would wait for the first for ever
    import threading
    done = []

    def nested():
        with compile_lock():
            with compile_lock():
                done.append(1)
            done.append(2)

    t = threading.Thread(target=nested, daemon=True)
    t.start()
    t.join(30)
    assert done == [1, 2]
