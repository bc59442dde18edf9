import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from stats import sequential
from stats.checkpoint import Checkpoint, decode_batch, encode_batch, read_lines

ROOT = Path(__file__).resolve().parents[1]
HEADER = {"method": "sequential", "p": 0.01, "seed": 21, "batch_size": 100, "rel_precision": 0.3,
          "confidence": 0.95}
SEQ = dict(seed=21, rel_precision=0.3, batch_size=100)


def _bern(p):
    return lambda n, rng: rng.random(n) < p


def _same(a, b):
    return dataclasses.replace(a, seconds=0.0) == dataclasses.replace(b, seconds=0.0)


def _indices(path):
    lines, _ = read_lines(path)
    assert lines[0]["type"] == "header"
    return [rec["index"] for rec in lines[1:]]


SCRIPT = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {root!r})
    from stats import sequential
    from stats.checkpoint import Checkpoint

    def slow(n, rng):
        time.sleep(0.05)
        return rng.random(n) < 0.01

    ck = Checkpoint({path!r}, {header!r}, version="t", fingerprint="k")
    sequential.confidence_sequence(slow, checkpoint=ck, **{seq!r})
""")


def test_kill_and_resume_equals_uninterrupted_run(tmp_path):
    path = tmp_path / "run.jsonl"
    want = sequential.confidence_sequence(_bern(0.01), **SEQ)
    assert want.batches > 10                      # long enough to be killed midway
    script = SCRIPT.format(root=str(ROOT), path=str(path), header=HEADER, seq=SEQ)
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if path.exists() and path.read_bytes().count(b"\n") >= 3:
                break
            assert proc.poll() is None, "the checkpointed run ended before it could be killed"
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    done = _indices(path)
    assert 2 <= len(done) < want.batches
    ck = Checkpoint(path, HEADER, version="t", fingerprint="k", resume=True)
    with ck:
        got = sequential.confidence_sequence(_bern(0.01), checkpoint=ck, **SEQ)
    assert _same(got, want)
    assert _indices(path) == list(range(want.batches))   # none duplicated, none missing


def test_torn_last_line_is_ignored_and_inverse_resumes_exactly(tmp_path):
    path = tmp_path / "inv.jsonl"
    kw = dict(seed=4, edges=30, batch_size=200)
    header = {"method": "inverse", **kw}
    with Checkpoint(path, header) as ck:
        want = sequential.inverse_binomial(_bern(0.02), checkpoint=ck, **kw)
    lines = path.read_bytes().splitlines(keepends=True)
    assert len(lines) == want.batches + 1 and want.batches >= 4
    # keep the header and two batches, then half of the third line, no newline
    path.write_bytes(b"".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    assert _indices(path) == [0, 1]
    with Checkpoint(path, header, resume=True) as ck:
        assert len(ck.records) == 2
        got = sequential.inverse_binomial(_bern(0.02), checkpoint=ck, **kw)
    assert _same(got, want)
    assert _indices(path) == list(range(want.batches))


def test_invalid_json_last_line_is_ignored(tmp_path):
    path = tmp_path / "bad.jsonl"
    with Checkpoint(path, HEADER) as ck:
        ck.append(0, 21, np.zeros(5, dtype=bool))
    with open(path, "ab") as f:
        f.write(b'{"index": 1, "se\n')
    with Checkpoint(path, HEADER, resume=True) as ck:
        assert [r["index"] for r in ck.records] == [0]


def test_mismatched_header_is_refused_naming_the_field(tmp_path):
    path = tmp_path / "h.jsonl"
    Checkpoint(path, HEADER).close()
    with pytest.raises(ValueError, match="'rel_precision' differs"):
        Checkpoint(path, {**HEADER, "rel_precision": 0.1}, resume=True)
    with pytest.raises(ValueError, match="'extra' differs"):
        Checkpoint(path, {**HEADER, "extra": 1}, resume=True)


def test_mismatched_kernel_fingerprint_is_refused(tmp_path):
    path = tmp_path / "k.jsonl"
    Checkpoint(path, HEADER, fingerprint="aaaa").close()
    with pytest.raises(ValueError, match="kernel fingerprint differs"):
        Checkpoint(path, HEADER, fingerprint="bbbb", resume=True)


def test_duplicated_batch_index_is_refused(tmp_path):
    path = tmp_path / "d.jsonl"
    with Checkpoint(path, HEADER) as ck:
        ck.append(0, 21, np.zeros(5, dtype=bool))
        ck.append(0, 21, np.zeros(5, dtype=bool))
    with pytest.raises(ValueError, match="duplicated or missing"):
        Checkpoint(path, HEADER, resume=True)


def test_record_from_another_seed_is_refused(tmp_path):
    path = tmp_path / "s.jsonl"
    with Checkpoint(path, HEADER) as ck:
        sequential.fixed_n(_bern(0.1), seed=1, tosses=300, batch_size=100, checkpoint=ck)
    with Checkpoint(path, HEADER, resume=True) as ck, pytest.raises(ValueError, match="does not match"):
        sequential.fixed_n(_bern(0.1), seed=2, tosses=300, batch_size=100, checkpoint=ck)


def test_batches_round_trip_exactly():
    rng = np.random.default_rng(0)
    for out in (rng.random(50) < 0.1, rng.random((7, 2)), np.zeros(3, dtype=bool)):
        rec = {"n": out.shape[0], **json.loads(json.dumps(encode_batch(out)))}
        back = decode_batch(rec)
        assert back.dtype == out.dtype and np.array_equal(back, out)


def test_coin_run_estimate_resumes_and_refuses_a_changed_kernel(tmp_path):
    from coin_env.physics import Coin
    from coin_env.remote import run_estimate
    from coin_env.sampling import estimate, paper_scene

    scene = paper_scene(Coin(0.3, 0.4), 20.0)
    kw = dict(seed=8, rel_precision=0.2, batch_size=500)
    want, counter = estimate(scene, "sequential", **kw)
    path = tmp_path / "coin.jsonl"
    run_estimate(scene, "sequential", checkpoint_path=path, **kw)
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:3]))
    got, counter2, prov = run_estimate(scene, "sequential", checkpoint_path=path, resume=True, **kw)
    assert _same(got, want) and counter2.to_dict() == counter.to_dict()
    assert prov["resumed_batches"] == 2 and prov["kernel_fingerprint"]
    head = json.loads(lines[0])
    head["fingerprint"] = "0" * 16
    path.write_bytes(json.dumps(head).encode() + b"\n" + b"".join(lines[1:3]))
    with pytest.raises(ValueError, match="kernel fingerprint differs"):
        run_estimate(scene, "sequential", checkpoint_path=path, resume=True, **kw)
    path.write_bytes(b"".join(lines[:3]))
    with pytest.raises(ValueError, match="'seed' differs"):
        run_estimate(scene, "sequential", checkpoint_path=path, resume=True, **{**kw, "seed": 9})
