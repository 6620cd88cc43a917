"""Bad input to the benchmark's library calls: a clear ValueError naming the field and range."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from auv_gym.benchmark.stats import mean_halfwidth, stratified_halfwidth, t_quantile


@pytest.mark.parametrize("confidence", [1.5, 2.0, 1.0, 0.0, -0.1, math.nan, math.inf])
def test_a_confidence_outside_the_open_unit_interval_is_refused(confidence: float) -> None:
    # before: mean_halfwidth([1, 2], 1.5) was MeanCI(1.5, nan, ...) and t_quantile(1.0, 3) inf
    for call in (
        lambda: mean_halfwidth([1.0, 2.0], confidence),
        lambda: mean_halfwidth(np.zeros(3), confidence=confidence),
        lambda: mean_halfwidth([4.0], confidence),  # n = 1 returns early: checked anyway
        lambda: stratified_halfwidth([[1.0, 1.0], [2.0, 2.0]], confidence),  # zero spread
        lambda: t_quantile(confidence, 3),
    ):
        with pytest.raises(ValueError, match=r"confidence .*\(0, 1\)"):
            call()


def test_a_confidence_inside_the_interval_gives_the_t_interval() -> None:
    x = [1.0, 2.0, 4.0]
    ci = mean_halfwidth(x, 0.9)
    want = stats.t.ppf(0.95, 2) * np.std(x, ddof=1) / math.sqrt(3)
    assert ci.half_width == pytest.approx(want)
    assert ci.half_width < mean_halfwidth(x, 0.95).half_width


@pytest.mark.parametrize("cost", [-5.0, -1e-9, math.inf, -math.inf, math.nan, "3"])
def test_an_impossible_cost_is_refused(cost: object) -> None:
    # before: get_normalized_score("calm", -5.0) was 120.3 (a score above 100 from a cost < 0)
    from auv_gym.benchmark import get_normalized_score

    with pytest.raises(ValueError, match=r"cost .*\[0, inf\)"):
        get_normalized_score("calm", cost)  # type: ignore[arg-type]


def test_a_huge_finite_cost_is_refused_or_finite_never_minus_inf() -> None:
    # before: get_normalized_score("calm", 1e308) was -inf, which breaks any mean downstream
    from auv_gym.benchmark import get_normalized_score

    with pytest.raises(ValueError, match=r"cost .*too large"):
        get_normalized_score("calm", 1e308)
    s = get_normalized_score("calm", 1e300)
    assert math.isfinite(s) and s < -1e299
    assert get_normalized_score("calm", 0.0) > 1.0 > get_normalized_score("calm", 1e3)


@pytest.mark.parametrize("letter", ["a", "b", "c", "d"])
def test_the_library_takes_the_tier_letters_the_cli_takes(letter: str) -> None:
    # before: auv-gym score --tier a was the calm tier, get_normalized_score("a", ...) a ValueError
    from auv_gym.benchmark import check_tier, get_normalized_score
    from baselines.cli.score import parse_tiers

    (name,) = parse_tiers(letter)
    assert check_tier(letter) == name
    assert get_normalized_score(letter, 3.0) == get_normalized_score(name, 3.0)
    with pytest.raises(ValueError, match="tier"):
        check_tier("e")
