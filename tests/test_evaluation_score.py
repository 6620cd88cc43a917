"""The normalised score and the benchmark tiers: closed forms, coverage, reports."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats

from auv_gym.config import AUVConfig
from baselines.evaluation import (
    BENCHMARK_SETTINGS,
    FIG6_SETTINGS,
    STRONG_CURRENTS,
    Agent,
    EpisodeRecord,
    Evaluation,
    MissionSource,
    Setting,
    evaluate,
    leading_legs,
    load_evaluation,
    normalised_scores,
    oracle_plan,
    ratio_ci,
    summarize,
    write_report,
)
from baselines.evaluation.score import ORACLE_SCOPE, score_of

SETTING = Setting("s", "(s) synthetic")


def _records(agent: str, costs: dict[str, np.ndarray]) -> list[EpisodeRecord]:
    return [
        EpisodeRecord(
            agent,
            SETTING.name,
            m,
            e,
            e,
            1,
            float(c),
            float(c),
            float(c),
            0.0,
            0.0,
            1,
            True,
            False,
            False,
            [float(c)],
        )  # fmt: skip
        for m, cs in costs.items()
        for e, c in enumerate(cs)
    ]


def _evaluation(costs: dict[str, dict[str, np.ndarray]], **kw: object) -> Evaluation:
    missions = list(next(iter(costs.values())))
    n = len(next(iter(costs.values()))[missions[0]])
    recs = [r for a, by in costs.items() for r in _records(a, by)]
    return Evaluation(
        episodes=recs, agents=list(costs), settings=[SETTING],
        missions={m: np.array([[0.0, 0.0], [0.5, 0.0]]) for m in missions}, n_episodes=n,
        seed=0, base_config=AUVConfig(), trajectories={}, placements={}, wall_time={},
        **kw,  # type: ignore[arg-type]
    )  # fmt: skip


def test_ratio_interval_is_the_delta_method_in_closed_form() -> None:
    rng = np.random.default_rng(3)
    n, d = rng.normal(1.0, 0.5, 12), rng.normal(2.0, 0.7, 12)
    d = d + 0.6 * n  # correlated, as paired costs are
    r, half = ratio_ci([n], [d])
    assert r == pytest.approx(n.mean() / d.mean())
    c = np.cov(n, d)  # Var(N/D) ~ (Var n - 2 R Cov + R^2 Var d) / (len D^2)
    var = (c[0, 0] - 2 * r * c[0, 1] + r * r * c[1, 1]) / (12 * d.mean() ** 2)
    assert half == pytest.approx(stats.t.ppf(0.975, 11) * math.sqrt(var))
    # Two strata of unequal size: the mean of stratum means, Welch-Satterthwaite df.
    n2, d2 = rng.normal(0.3, 0.2, 5), rng.normal(1.0, 0.3, 5)
    r, half = ratio_ci([n, n2], [d, d2])
    big_d = (d.mean() + d2.mean()) / 2
    assert r == pytest.approx((n.mean() + n2.mean()) / 2 / big_d)
    v = [np.var(a - r * b, ddof=1) / len(a) for a, b in ((n, d), (n2, d2))]
    df = sum(v) ** 2 / (v[0] ** 2 / 11 + v[1] ** 2 / 4)
    assert half == pytest.approx(stats.t.ppf(0.975, df) * math.sqrt(sum(v)) / 2 / abs(big_d))


def test_score_is_exact_when_the_agent_closes_a_fixed_share_of_every_gap() -> None:
    rng = np.random.default_rng(0)
    b = [rng.normal(10, 2, 8), rng.normal(20, 3, 8)]
    o = [x - rng.uniform(0.5, 2.0, 8) for x in b]
    a = [x - 0.3 * (x - y) for x, y in zip(b, o, strict=True)]
    imp, gap, score, half, ok = score_of(b, o, a)
    assert ok and score == pytest.approx(0.3, abs=1e-12) and half == pytest.approx(0, abs=1e-12)
    assert score_of(b, o, b)[2:4] == (0.0, 0.0)  # the blind agent: 0, no spread
    assert score_of(b, o, o)[2] == pytest.approx(1.0) and score_of(b, o, o)[3] < 1e-12
    worse = [x + 1.0 for x in b]  # an agent worse than the blind one scores below 0
    assert score_of(b, o, worse)[2] < 0
    assert gap.mean == pytest.approx(np.mean([np.mean(x - y) for x, y in zip(b, o, strict=True)]))
    assert imp.mean == pytest.approx(0.3 * gap.mean)


def test_score_is_not_available_where_the_headroom_interval_reaches_zero() -> None:
    rng = np.random.default_rng(1)
    b = [rng.normal(10, 1, 6)]
    o = [b[0] + rng.normal(0.0, 0.5, 6)]  # no real gap: the oracle is no better
    imp, gap, score, half, ok = score_of(b, o, [b[0] - 0.1])
    assert gap.ci_low <= 0 and not ok and math.isnan(score) and math.isnan(half)


def test_score_interval_covers_the_true_score_at_the_nominal_rate() -> None:
    # Common noise w per episode (shared by the three agents, as on common random numbers);
    # mission gaps 1 and 2, improvements 0.5 and 0.7: true score (0.6) / (1.5) = 0.4.
    rng = np.random.default_rng(7)
    mu_b, mu_o, mu_a = np.array([10.0, 12.0]), np.array([9.0, 10.0]), np.array([9.5, 11.3])
    truth = np.mean(mu_b - mu_a) / np.mean(mu_b - mu_o)
    trials, hits, e = 1500, 0, 16
    for _ in range(trials):
        w = rng.normal(size=(2, e))
        b = [mu_b[m] + w[m] + 0.3 * rng.normal(size=e) for m in range(2)]
        o = [mu_o[m] + 0.8 * w[m] + 0.3 * rng.normal(size=e) for m in range(2)]
        a = [mu_a[m] + 0.9 * w[m] + 0.3 * rng.normal(size=e) for m in range(2)]
        _, _, score, half, ok = score_of(b, o, a)
        assert ok
        hits += abs(score - truth) <= half
    assert abs(hits / trials - 0.95) < 3.5 * math.sqrt(0.95 * 0.05 / trials)


def _synthetic() -> dict[str, dict[str, np.ndarray]]:
    rng = np.random.default_rng(5)
    b = {"m1": rng.normal(10, 1, 10), "m2": rng.normal(14, 1, 10)}
    o = {m: x - 2.0 - 0.2 * rng.random(10) for m, x in b.items()}
    a = {m: x - 0.5 * (x - o[m]) + 0.05 * rng.normal(size=10) for m, x in b.items()}
    return {"HJB": b, "PPO": a, "oracle": o}


def test_report_carries_the_scores_in_table_csv_and_json(tmp_path: Path) -> None:
    costs = _synthetic()
    ev = _evaluation(costs)
    scores = {(s.agent, s.mission): s for s in normalised_scores(ev)}
    b, o, a = (costs[k] for k in ("HJB", "oracle", "PPO"))
    want = np.mean([np.mean(b[m] - a[m]) for m in b]) / np.mean([np.mean(b[m] - o[m]) for m in b])
    assert scores[("PPO", "all")].score == pytest.approx(want)
    assert 0.4 < want < 0.6 and scores[("PPO", "all")].available
    assert scores[("HJB", "all")].score == 0.0 and scores[("oracle", "all")].score == 1.0
    m1 = np.mean(b["m1"] - a["m1"]) / np.mean(b["m1"] - o["m1"])
    assert scores[("PPO", "m1")].score == pytest.approx(m1)

    write_report(ev, tmp_path, figures=False, echo=False)
    table = (tmp_path / "table.md").read_text()
    assert "Normalised score (0 = `HJB`, 1 = `oracle`, the per-leg optimum)" in table
    assert f"{want:.2f} ± " in table
    rows = list(csv.DictReader(open(tmp_path / "scores.csv", encoding="utf-8")))
    row = next(r for r in rows if r["agent"] == "PPO" and r["mission"] == "all")
    assert float(row["score"]) == pytest.approx(want)
    assert float(row["score_ci_low"]) < want < float(row["score_ci_high"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["oracle"] == "oracle" and "delta method" in summary["score_method"]
    js = next(s for s in summary["scores"] if s["agent"] == "PPO" and s["mission"] == "all")
    assert js["score"] == pytest.approx(want) and js["gap"]["ci_low"] > 0


def test_a_restricted_oracle_is_scored_on_its_own_missions_only(tmp_path: Path) -> None:
    costs = _synthetic()
    costs["oracle"] = {"m1": costs["oracle"]["m1"]}
    ev = _evaluation(costs, agent_missions={"oracle": ["m1"]})
    ev.episodes = [r for r in ev.episodes if not (r.agent == "oracle" and r.mission == "m2")]
    summary = summarize(ev)
    assert {s.mission for s in summary.scores} == {ORACLE_SCOPE, "m1"}
    by = {(s.agent, s.mission): s.score for s in summary.scores}
    assert by[("PPO", ORACLE_SCOPE)] == by[("PPO", "m1")]
    # No "all" row for the oracle in the main table; the paired HJB rows are per scope.
    assert not [g for g in summary.groups if g.agent == "oracle" and g.mission == "all"]
    assert [g for g in summary.groups if g.agent == "oracle" and g.mission == "m1"]
    write_report(ev, tmp_path, figures=False, echo=False)
    table = (tmp_path / "table.md").read_text()
    assert "`oracle` ran only 1 of the 2 missions: `m1`." in table
    assert "The oracle's missions (1 of 2)" in table
    back = load_evaluation(tmp_path)
    assert back.agent_missions == {"oracle": ["m1"]}
    assert summarize(back).scores == summary.scores


def test_no_score_without_an_oracle() -> None:
    costs = _synthetic()
    del costs["oracle"]
    summary = summarize(_evaluation(costs))
    assert summary.oracle is None and summary.scores == []
    assert "scores" not in summary.to_dict()


def test_the_strong_current_tier_doubles_the_rms_current() -> None:
    from auv_gym.currents import CurrentBank

    assert BENCHMARK_SETTINGS[:3] == FIG6_SETTINGS and BENCHMARK_SETTINGS[3] is STRONG_CURRENTS
    base = AUVConfig()
    strong, default = STRONG_CURRENTS.config(base), FIG6_SETTINGS[1].config(base)
    assert strong.current_rms_speed == pytest.approx(0.8 * base.v)
    bs, bd = CurrentBank.from_config(strong), CurrentBank.from_config(default)
    assert bs is not None and bd is not None
    assert bs.rms_speed == pytest.approx(2.0 * bd.rms_speed, rel=1e-6)
    assert strong.sigma == default.sigma == 0.05


def test_leading_legs_and_the_oracle_plan() -> None:
    long = MissionSource(np.array([[0.0, 0.0], [0.5, 0], [1.0, 0], [1.5, 0]]), "random")
    short = np.array([[0.0, 0.0], [0.5, 0.0]])
    cut = leading_legs({"long": long, "short": short}, 2)
    assert list(cut) == ["long_first2", "short"]
    np.testing.assert_array_equal(cut["long_first2"].waypoints, long.waypoints[:3])
    assert cut["long_first2"].kind == "random (first 2 legs)"
    missions, only = oracle_plan({"long": long, "short": short}, "oracle", legs=2, max_missions=1)
    assert list(missions) == ["long", "short", "long_first2"] and only == {
        "oracle": ["long_first2"]
    }
    assert oracle_plan({"long": long}, "oracle", full=True) == ({"long": long}, {})
    with pytest.raises(ValueError, match="legs"):
        leading_legs({"long": long}, 0)


class Pursuit:
    def predict(
        self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:  # fmt: skip
        return np.clip(3.0 * obs[:, 1:2], -1, 1).astype(np.float32), state


def test_evaluate_restricts_agents_to_their_missions() -> None:
    hop = np.array([[1.0, 1.0], [1.4, 1.3]])
    sq = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]])
    agents = {"HJB": Agent.fixed("HJB", Pursuit(), "paper"),
              "oracle": Agent.fixed("oracle", Pursuit(), "paper")}  # fmt: skip
    ev = evaluate(agents, {"hop": hop, "sq": sq}, FIG6_SETTINGS[:1], 3, 0, progress=False,
                  agent_missions={"oracle": ["sq"]})  # fmt: skip
    assert {r.mission for r in ev.episodes if r.agent == "oracle"} == {"sq"}
    same = {(r.mission, r.episode): r.cost for r in ev.episodes if r.agent == "HJB"}
    for r in ev.episodes:  # the same predictor on the same seeds: the same episodes
        assert r.cost == same[(r.mission, r.episode)]
    for bad, match in (({"nobody": ["sq"]}, "not an agent"), ({"oracle": ["x"]}, "unknown"),
                       ({"oracle": []}, "non-empty")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            evaluate(agents, {"hop": hop, "sq": sq}, FIG6_SETTINGS[:1], 1, 0, progress=False,
                     agent_missions=bad)  # fmt: skip


HOP = np.array([[1.0, 1.0], [1.4, 1.3]])
SQUARE = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]])


def test_a_missions_fixed_placement_is_the_one_its_episode_0_meets() -> None:
    from baselines.evaluation import episode0_placements

    setting = FIG6_SETTINGS[1]
    missions = {"hop": HOP, "sq": SQUARE}
    ev = evaluate({"p": Agent.fixed("p", Pursuit(), "paper")}, missions, [setting], 3, 4,
                  progress=False)  # fmt: skip
    fixed = episode0_placements(setting.config(AUVConfig()), missions, 4)
    for m in missions:
        recs = [r for r in ev.episodes if r.mission == m]
        assert fixed[m] == recs[0].placement == ev.placements[(setting.name, m)]
        assert len({r.placement for r in recs}) == 3  # free placements vary per episode
    assert fixed["hop"] != fixed["sq"]
    assert set(episode0_placements(AUVConfig(), missions, 4).values()) == {None}


def test_fixed_current_gives_every_episode_its_missions_placement_and_fresh_noise() -> None:
    setting = FIG6_SETTINGS[1]
    missions = {"hop": HOP, "sq": SQUARE}
    agent = {"p": Agent.fixed("p", Pursuit(), "paper")}
    free = evaluate(agent, missions, [setting], 3, 4, progress=False)
    ev = evaluate(agent, missions, [setting], 3, 4, progress=False, fixed_current=True)
    for m in missions:
        recs = [r for r in ev.episodes if r.mission == m]
        assert {r.placement for r in recs} == {ev.placements[(setting.name, m)]}
        assert len({r.cost for r in recs}) == 3  # headings and noise still vary
        # Episode 0 is the free run's episode 0 (its own placement): identical.
        assert vars(recs[0]) == vars(next(r for r in free.episodes if r.mission == m))
    summary = summarize(ev).to_dict()
    assert summary["fixed_current"] is True
    fixed_hop = ev.placements[(setting.name, "hop")]
    assert fixed_hop is not None
    assert summary["current_placements"][setting.name]["hop"] == list(fixed_hop)
