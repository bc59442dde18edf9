import pytest

from coin_env import accuracy
from coin_env.figures import plot_accuracy
from coin_env.physics import Coin
from coin_env.sampling import paper_scene


@pytest.fixture(scope="module")
def small_study():
    num = accuracy.numerical_study(betas=(0.3,), z_drop=50.0, tosses=3000, repeats=1,
                                   knobs={"contact_tol": (1e-8, 1e-12), "max_events": (5, 20_000),
                                          "z_drop": (50.0, 1e4)})
    stat = accuracy.statistical_study(paper_scene(Coin(0.3, 0.4), 50.0), precisions=(0.3, 0.15), seed=2)
    return accuracy.AccuracyStudy(num, num, stat, 50.0, 50.0, 3000, 0)


def test_numerical_rows_compare_with_the_reference(small_study):
    rows = {(r.knob, r.value): r for r in small_study.numerical}
    assert rows[("max_events", 5)].truncated > 0            # a tight cap truncates, and is counted
    assert rows[("max_events", 20_000)].truncated == 0
    for r in small_study.numerical:
        assert 0.0 <= r.flip_fraction <= 1.0 and r.tosses_per_second > 0
        # the bias is a difference of counts on the same launches, its SE from the discordant pairs
        assert r.bias == pytest.approx((r.edges - r.edges_ref) / r.tosses)
        # |edges - edges_ref| cannot exceed the discordant pairs, (bias_se * n)^2
        discordant = round((r.bias_se * r.tosses) ** 2)
        assert abs(r.edges - r.edges_ref) <= discordant


def test_statistical_rows_reach_their_targets(small_study):
    for r in small_study.statistical:
        if r.measured and r.method in ("sequential", "inverse", "importance"):
            assert r.achieved <= r.target + 1e-12
            assert r.ci[0] <= r.p_edge <= r.ci[1]
        assert r.cpu_seconds > 0
    assert {r.method for r in small_study.statistical} == {"plain", "sequential", "inverse", "importance"}


def test_markdown_and_pareto_plot(small_study):
    text = accuracy.render_markdown(small_study, "coin-toss accuracy --quick")
    assert "coin-toss accuracy --quick" in text and text.count("\n| ") > 8
    fig = plot_accuracy(small_study)
    assert len(fig.axes) == 2 and fig.axes[0].get_xscale() == "log"
