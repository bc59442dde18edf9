from coin_env.physics import _purge_stale_jit_cache


def test_a_source_edit_purges_the_whole_jit_cache(tmp_path):
    (tmp_path / "flight.py").write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = cache / "kernel.toss-1.py311.nbi"
    stale.write_text("old")
    _purge_stale_jit_cache(tmp_path)
    assert not stale.exists()                         # no stamp yet: purged
    fresh = cache / "kernel.toss-1.py311.nbc"
    fresh.write_text("new")
    _purge_stale_jit_cache(tmp_path)
    assert fresh.exists()                             # sources unchanged: kept
    (tmp_path / "flight.py").write_text("x = 2\n")   # an edit in another file than kernel.py
    _purge_stale_jit_cache(tmp_path)
    assert not fresh.exists()
