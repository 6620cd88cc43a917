"""The aggregate's per-seed table (per_seed.csv and its aggregate.md section) against a hand
computation on a synthetic score table, and the mission costs it reads from a report."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from baselines.aggregate import (
    ScoreTable,
    aggregate,
    merge,
    read_report,
    write_aggregate,
)
from baselines.aggregate.report import per_seed_rows
from baselines.cli import exit_status

MISSIONS = ("m1", "m2", "m3", "m4")


def _table(rng: np.random.Generator) -> tuple[ScoreTable, dict]:
    """Setting ``b``: HJB (one run, score 0), PPO seeds 0, 3, 7, SAC seeds 1, 2; mission
    ``m3`` has a NaN score for PPO seed 3, so the aggregate leaves it out. Setting ``d``:
    HJB and PPO seeds 0, 1, every mission. Costs on every row but SAC seed 2 on ``m4``."""
    t, raw = ScoreTable(), {}
    runs = {"b": {"HJB": [0], "PPO": [0, 3, 7], "SAC": [1, 2]}, "d": {"HJB": [0], "PPO": [0, 1]}}
    for setting, agents in runs.items():
        for agent, seeds in agents.items():
            for seed in seeds:
                for m in MISSIONS:
                    score = 0.0 if agent == "HJB" else float(rng.normal(0.4, 0.3))
                    if (setting, agent, seed, m) == ("b", "PPO", 3, "m3"):
                        score = math.nan
                    cost = float(rng.uniform(50.0, 150.0))
                    if (setting, agent, seed, m) == ("b", "SAC", 2, "m4"):
                        cost = None
                    raw[(setting, agent, seed, m)] = (score, cost)
                    t.add((setting, agent, seed, m), score, "synthetic", cost)
    return t, raw


def _hand(raw: dict, setting: str, agent: str, seed: int, missions) -> tuple[float, float]:
    scores = [raw[(setting, agent, seed, m)][0] for m in missions]
    costs = [raw[(setting, agent, seed, m)][1] for m in missions]
    mean_cost = sum(costs) / len(costs) if None not in costs else math.nan
    return sum(scores) / len(scores), mean_cost


def test_per_seed_means_equal_a_hand_computation_over_the_aggregated_missions(tmp_path):
    table, raw = _table(np.random.default_rng(5))
    res = aggregate(table, 0, reps=50, profile_reps=20)
    paths = write_aggregate(res, table, tmp_path, plots=False)
    with open(paths["per_seed"], newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    got = {(r["setting"], r["agent"], int(r["seed"])): r for r in rows}
    expected_keys = {("b", "HJB", 0), ("b", "PPO", 0), ("b", "PPO", 3), ("b", "PPO", 7),
                     ("b", "SAC", 1), ("b", "SAC", 2), ("d", "HJB", 0), ("d", "PPO", 0),
                     ("d", "PPO", 1)}  # fmt: skip
    assert set(got) == expected_keys
    used = {"b": ("m1", "m2", "m4"), "d": MISSIONS}  # m3 left out of b (a NaN score)
    for (setting, agent, seed), r in got.items():
        score, cost = _hand(raw, setting, agent, seed, used[setting])
        assert int(r["n_missions"]) == len(used[setting])
        assert float(r["mean_score"]) == pytest.approx(score, rel=1e-12)
        if math.isnan(cost):
            assert r["mean_mission_cost"] == ""
        else:
            assert float(r["mean_mission_cost"]) == pytest.approx(cost, rel=1e-12)
    # the mean over all four missions of b would differ (power against a naive mean)
    s0 = [raw[("b", "PPO", 0, m)][0] for m in MISSIONS]
    assert abs(float(got[("b", "PPO", 0)]["mean_score"]) - sum(s0) / 4) > 1e-6
    # best seed: the highest mean score of the agent's seeds; none for a single run
    for setting, agent, seeds in (("b", "PPO", (0, 3, 7)), ("b", "SAC", (1, 2)),
                                  ("d", "PPO", (0, 1))):  # fmt: skip
        means = {s: _hand(raw, setting, agent, s, used[setting])[0] for s in seeds}
        best = max(means, key=means.get)
        assert [s for s in seeds if got[(setting, agent, s)]["best_seed"] == "True"] == [best]
    assert got[("b", "HJB", 0)]["best_seed"] == "False"
    md = paths["table"].read_text(encoding="utf-8")
    section = md[md.index("## Per seed") :]
    assert "### Setting `b` (3 missions)" in section and "### Setting `d` (4 missions)" in section
    b_ppo3 = _hand(raw, "b", "PPO", 3, used["b"])
    assert f"| PPO | 3 | {b_ppo3[0]:.3f} | {b_ppo3[1]:.3f} |" in section.replace(" *", "")
    sac2 = [line for line in section.splitlines() if line.startswith("| SAC | 2")]
    assert len(sac2) == 1 and sac2[0].endswith("| — |")  # a cost missing: no mean
    for p in tmp_path.iterdir():  # only per_seed.csv left: it alone is refused
        if p.name != "per_seed.csv":
            p.unlink()
    before = paths["per_seed"].read_bytes()
    with pytest.raises(ValueError, match="per_seed.csv exists"):
        write_aggregate(res, table, tmp_path, plots=False)
    assert paths["per_seed"].read_bytes() == before and not (tmp_path / "aggregate.md").exists()


def test_per_seed_rows_follow_the_tables_scores_not_a_copy():
    table, _ = _table(np.random.default_rng(1))
    res = aggregate(table, 0, reps=50, profile_reps=20)
    before = {(r.setting, r.agent, r.seed): r.mean_score for r in per_seed_rows(res, table)}
    table.scores[("d", "PPO", 1, "m2")] += 4.0
    after = {(r.setting, r.agent, r.seed): r.mean_score for r in per_seed_rows(res, table)}
    assert after[("d", "PPO", 1)] == pytest.approx(before[("d", "PPO", 1)] + 1.0)
    assert after[("d", "PPO", 0)] == before[("d", "PPO", 0)]


def test_report_mission_costs_are_read_merged_and_reach_per_seed_csv(tmp_path, capsys):
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "summary.json").write_text(json.dumps({"missions": {"m": [], "n": []}}))
    (rep / "scores.csv").write_text(
        "setting,mission,agent,available,score,mission_cost\n"
        "b,all,PPO-s1,True,0.5,999\n"
        "b,m,PPO-s1,True,0.25,100.0\nb,n,PPO-s1,True,0.75,120.0\n"
        "b,m,PPO-s2,True,0.5,90.0\nb,n,PPO-s2,True,1.0,\n"
        "b,m,HJB,True,0.0,130.0\nb,n,HJB,True,0.0,140.0\n",
        encoding="utf-8",
    )
    t = read_report(rep)
    assert t.costs[("b", "PPO", 1, "m")] == 100.0 and ("b", "PPO", 2, "n") not in t.costs
    assert merge([t]).costs == t.costs
    out = tmp_path / "agg"
    assert exit_status(["aggregate", str(rep), "--out", str(out), "--reps", "50", "--profile-reps", "20",
                           "--no-plots"]) == 0  # fmt: skip
    with open(out / "per_seed.csv", newline="", encoding="utf-8") as fh:
        rows = {(r["agent"], r["seed"]): r for r in csv.DictReader(fh)}
    assert float(rows[("PPO", "1")]["mean_score"]) == 0.5
    assert float(rows[("PPO", "1")]["mean_mission_cost"]) == 110.0
    assert float(rows[("PPO", "2")]["mean_score"]) == 0.75
    assert rows[("PPO", "2")]["mean_mission_cost"] == ""  # a cost missing: no mean
    assert rows[("PPO", "2")]["best_seed"] == "True" and rows[("HJB", "0")]["n_missions"] == "2"
    (rep / "scores.csv").write_text(
        "setting,mission,agent,available,score,mission_cost\nb,m,HJB,True,0.0,cheap\n",
        encoding="utf-8",
    )
    with pytest.raises(ValueError, match="line 2, column 'mission_cost'"):
        read_report(rep)
