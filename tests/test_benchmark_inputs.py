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
