import math

import pytest

from stats.coverage import coverage_study

NOMINAL = 0.95


def _tol(r):
    return 3 * math.sqrt(NOMINAL * (1 - NOMINAL) / r)


def test_valid_designs_cover_at_rare_p():
    r = 300
    rows = coverage_study(p_values=(1e-2, 1e-3, 1e-4), replicates=r, rel_precision=0.4,
                          confidence=NOMINAL, seed=2024, methods=("sequential", "inverse"))
    assert len(rows) == 6
    for row in rows:
        assert row.coverage >= NOMINAL - _tol(r), row
        assert row.mean_rel_half_width <= 0.4


def test_valid_designs_cover_with_other_batch_size():
    r = 200
    rows = coverage_study(p_values=(1e-3,), replicates=r, rel_precision=0.4,
                          confidence=NOMINAL, seed=7, methods=("sequential", "inverse"),
                          batch_size=997)
    for row in rows:
        assert row.batch_size == 997
        assert row.coverage >= NOMINAL - _tol(r), row


def test_naive_optional_stopping_undercovers():
    # For rare p the relative width depends almost only on the hit count, the
    # naive rule is close to inverse sampling and its shortfall is small; at
    # p = 0.6 with one look per toss stopping favours high p_hat: ~0.93.
    r = 6000
    (row,) = coverage_study(p_values=(0.6,), replicates=r, rel_precision=0.2,
                            confidence=NOMINAL, seed=11, methods=("naive",), batch_size=1)
    assert row.coverage < NOMINAL - _tol(r), row


def test_coverage_study_rejects_bad_input():
    with pytest.raises(ValueError, match="methods"):
        coverage_study(methods=("wald",), replicates=1)
    with pytest.raises(ValueError, match="rel_precision"):
        coverage_study(rel_precision=0, replicates=1)
    with pytest.raises(ValueError, match="p_values"):
        coverage_study(p_values=(0.0,), replicates=1)
