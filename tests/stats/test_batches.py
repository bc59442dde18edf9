import json

import numpy as np
import pytest

from stats.batches import batch_rng, batch_sizes, iter_batches
from stats.result import Estimate


def _bern(p):
    return lambda n, rng: rng.random(n) < p


def test_batch_sizes_sum_to_budget():
    assert list(batch_sizes(4, 10)) == [4, 4, 2]


def test_batch_rng_matches_spawn():
    children = np.random.SeedSequence(7).spawn(5)
    for i in (0, 3, 4):
        a = batch_rng(7, i).random(4)
        b = np.random.default_rng(children[i]).random(4)
        assert np.array_equal(a, b)


def test_iter_batches_matches_spawned_children():
    children = np.random.SeedSequence(11).spawn(3)
    got = [h for _, h in iter_batches(_bern(0.5), 11, 8, 24)]
    want = [np.random.default_rng(c).random(8) < 0.5 for c in children]
    assert all(np.array_equal(g, w) for g, w in zip(got, want))


def test_iter_batches_rejects_wrong_shape():
    with pytest.raises(ValueError, match="shape"):
        list(iter_batches(lambda n, rng: np.zeros(n + 1, bool), 0, 4, 8))


@pytest.mark.parametrize("name, kw", [("batch_size", dict(batch_size=0, max_tosses=3)),
                                      ("max_tosses", dict(batch_size=2, max_tosses=0))])
def test_bad_sizes_raise(name, kw):
    with pytest.raises(ValueError, match=name):
        list(batch_sizes(**kw))


def test_seed_none_raises():
    with pytest.raises(ValueError, match="seed"):
        list(iter_batches(_bern(0.5), None, 4, 8))


def test_estimate_to_dict_is_json():
    e = Estimate(p_edge=np.float64(0.1), ci=(0.05, 0.2), confidence=0.95, tosses=10, edges=1,
                 method="plain", seconds=0.0, batches=1, stopped="fixed", extra={"a": (1, 2)})
    d = e.to_dict()
    assert d["ci"] == [0.05, 0.2] and d["extra"]["a"] == [1, 2]
    json.dumps(d)
