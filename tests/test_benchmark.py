"""auv_gym.benchmark: tier ids, the scoring API on the shipped suite, its errors and imports.

The shipped references are the blind HJB law's and the oracle's per-episode costs on the
suite's fixed episodes; a policy is scored paired with them. The blind law itself must
therefore score exactly 0 on both tracks (its costs reproduce to the bit), and a weaker
law clearly below 0.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the tier ids)
from auv_gym.benchmark import (
    SUITE_VERSION,
    TIER_IDS,
    TIERS,
    evaluate,
    get_normalized_score,
    load_references,
    load_suite,
    tier_config,
)
from auv_gym.benchmark.scoring import HEADROOM_FLOOR, track_score
from auv_gym.config import AUVConfig


def heading_law(obs: np.ndarray) -> np.ndarray:
    """``clip(3 phi)``: blind to the current and the noise, weaker than the HJB law."""
    return np.clip(3.0 * obs[:, 1], -1.0, 1.0)


def test_tier_ids_make_the_tier_configs_and_kwargs_override() -> None:
    for tier in TIERS:
        env = gym.make(TIER_IDS[tier])
        assert env.unwrapped.config == tier_config(tier)
        env.close()
    assert tier_config("strong").current_strength == 0.8
    assert tier_config("calm").current_model == "none"
    assert tier_config("noisy").sigma == 0.25
    env = gym.make("AUVWaypoint-Noisy-v0", sigma=0.1)
    assert env.unwrapped.config.sigma == 0.1 and env.unwrapped.config.current_model == "gradient"
    env.close()
    venv = gym.make_vec(
        "AUVWaypoint-Strong-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    assert venv.unwrapped.config == tier_config("strong")
    venv.close()
    assert gym.make("AUVWaypoint-v0").unwrapped.config == AUVConfig()


def test_the_evaluation_settings_are_the_tiers() -> None:
    from baselines.evaluation import BENCHMARK_SETTINGS

    assert [s.config(AUVConfig()) for s in BENCHMARK_SETTINGS] == [tier_config(t) for t in TIERS]


def test_the_shipped_references_cover_the_suite_and_are_versioned() -> None:
    suite = load_suite()
    assert suite.version == SUITE_VERSION
    for tier in TIERS:
        refs = load_references(tier)  # verifies checksums, version, coverage
        assert refs.suite_sha256 == suite.sha256 and refs.tier == tier
        assert len(suite.missions[tier]) >= 4 and len(suite.legs[tier]) >= 4


def test_the_blind_law_scores_exactly_zero_on_both_tracks() -> None:
    # An object with SB3's predict; its costs reproduce the shipped ones bit for bit, so
    # every paired difference is 0: the score, and both ends of its interval, are 0.
    from baselines.suite import blind_agent

    res = evaluate(blind_agent("currents"), tier="currents", episodes=4)
    assert res.score == 0.0 and res.ci == (0.0, 0.0)
    assert res.leg_score == 0.0 and res.leg_ci == (0.0, 0.0)
    assert res.cost == res.blind_cost and res.leg_cost == res.leg_blind_cost
    assert all(row["score"] == 0.0 for row in res.missions + res.legs)


def test_a_weaker_law_scores_clearly_below_zero() -> None:
    # The test's power: a heading law aiming 0.3 rad off the target flies every leg dearer.
    # (The plain clip(3 phi) is no weaker than the blind law on these 4-leg missions: it
    # scores +0.03 at 0.4 v and +0.01 at 0.8 v; docs/BENCHMARK.md.)
    res = evaluate(lambda obs: np.clip(3.0 * (obs[:, 1] - 0.3), -1.0, 1.0), tier="currents")
    assert res.ci[1] < 0.0 and res.leg_ci[1] < 0.0, res.summary_line()
    # the D4RL map agrees with evaluate on the whole suite
    assert res.score == pytest.approx(get_normalized_score("currents", res.cost), rel=1e-9)
    leg = get_normalized_score("currents", res.leg_cost, "leg")
    assert res.leg_score == pytest.approx(leg, rel=1e-9)
    json.dumps(res.to_dict(), allow_nan=False)


def test_normalized_score_is_0_at_the_blind_law_and_1_at_the_oracle() -> None:
    for tier in ("currents", "strong"):
        refs = load_references(tier)
        b = float(np.mean([v.mean() for v in refs.costs["blind"]["mission"].values()]))
        o = float(np.mean([v.mean() for v in refs.costs["oracle"]["mission"].values()]))
        assert get_normalized_score(tier, b) == 0.0
        assert get_normalized_score(tier, o) == pytest.approx(1.0, rel=1e-12)


def test_a_headroom_below_the_floor_is_floored() -> None:
    blind = [np.array([100.0, 102.0]), np.array([50.0, 52.0])]
    oracle = [b + 0.1 for b in blind]  # the oracle ties (here: a hair worse)
    agent = [b - 1.0 for b in blind]
    s = track_score(blind, oracle, agent)
    assert s.floored and s.denominator == pytest.approx(HEADROOM_FLOOR * 76.0)
    assert s.score == pytest.approx(1.0 / (HEADROOM_FLOOR * 76.0))
    assert s.ci == (s.score, s.score)  # every paired improvement is exactly 1.0
    s2 = track_score(blind, [b - 10.0 for b in blind], agent)  # 13 % headroom: a ratio
    assert not s2.floored and s2.score == pytest.approx(0.1)


def test_one_episode_gives_a_finite_score_and_an_infinite_interval() -> None:
    res = evaluate(heading_law, tier="calm", episodes=1)
    for score, ci in ((res.score, res.ci), (res.leg_score, res.leg_ci)):
        assert math.isfinite(score)
        assert ci == (-math.inf, math.inf)
    assert res.to_dict()["ci"] == [None, None]
    two = evaluate(heading_law, tier="calm", episodes=2)
    assert all(math.isfinite(x) for x in (*two.ci, *two.leg_ci))


@pytest.mark.parametrize(
    ("kwargs", "exc", "words"),
    [
        ({"tier": "windy"}, ValueError, ("tier", "'calm'", "'strong'")),
        ({"obs_mode": "pixels"}, ValueError, ("obs_mode", "'paper'", "'patch'")),
        ({"episodes": 0}, ValueError, ("episodes", "[1, 32]")),
        ({"episodes": 33}, ValueError, ("episodes", "[1, 32]")),
        ({"episodes": 2.0}, ValueError, ("episodes", "[1, 32]")),
        ({"seed": 3}, ValueError, ("seed", "set_random_seed")),
        ({"obs_config": {"sigma": 1.0}}, ValueError, ("obs_config", "sigma")),
    ],
)
def test_bad_arguments_name_the_field_and_the_allowed_values(
    kwargs: dict[str, object], exc: type[Exception], words: tuple[str, ...]
) -> None:
    with pytest.raises(exc) as info:
        evaluate(heading_law, **{"tier": "calm", **kwargs})  # type: ignore[arg-type]
    assert all(w in str(info.value) for w in words), str(info.value)


def test_bad_policies_are_refused_clearly() -> None:
    with pytest.raises(TypeError, match="callable .* predict"):
        evaluate(42, tier="calm", episodes=1)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        evaluate(lambda obs: np.zeros(3), tier="calm", episodes=1)
    with pytest.raises(ValueError, match="track"):
        get_normalized_score("calm", 1.0, track="laps")
    with pytest.raises(ValueError, match="cost"):
        get_normalized_score("calm", math.nan)


def test_scoring_a_callable_imports_no_heavy_package() -> None:
    code = (
        "import sys, numpy as np\n"
        "from auv_gym.benchmark import evaluate\n"
        "r = evaluate(lambda o: np.clip(3 * o[:, 1], -1, 1), tier='calm', episodes=1)\n"
        "bad = [m for m in ('torch', 'numba', 'matplotlib', 'baselines', 'stable_baselines3')\n"
        "       if m in sys.modules]\n"
        "print(bad, r.score)\n"
        "assert not bad, bad\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
