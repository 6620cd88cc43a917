"""rliable aggregates: interval coverage on a known IQM, probability of improvement by
brute force, the score table's readers, the written files and the multi-seed path."""

from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize, stats

from baselines.aggregate import (
    ScoreTable,
    _rliable,
    aggregate,
    interval_estimates,
    pairwise_improvement,
    probability_of_improvement,
    read_report,
    read_table_csv,
    write_aggregate,
)
from baselines.cli import exit_status

# -- a known IQM: the equal-weight mixture of exponentials of scales LAM (one per mission)
LAM = np.array([0.5, 1.0, 2.0])


def mixture_iqm(lam: np.ndarray) -> float:
    """IQM of the mixture (1/M) sum_m Exp(scale lam_m): its quartiles by root finding, then
    (1/0.5) (1/M) sum_m int_q1^q3 x f_m(x) dx with int x f = [-(x + lam) e^(-x/lam)]."""
    cdf = lambda x: float(np.mean(1.0 - np.exp(-x / lam)))  # noqa: E731
    q1 = optimize.brentq(lambda x: cdf(x) - 0.25, 0.0, 100.0)
    q3 = optimize.brentq(lambda x: cdf(x) - 0.75, 0.0, 100.0)
    part = (q1 + lam) * np.exp(-q1 / lam) - (q3 + lam) * np.exp(-q3 / lam)
    return float(2.0 * np.mean(part))


def _iqm(x: np.ndarray) -> np.ndarray:
    return np.array([stats.trim_mean(x, 0.25, axis=None)])


def test_mixture_iqm_reference_agrees_with_a_huge_sample():
    n = 400_000
    sample = np.random.default_rng(7).exponential(LAM, size=(n, LAM.size))
    est = stats.trim_mean(sample, 0.25, axis=None)
    # the trimmed mean's SE is below the sd of the middle half / sqrt(n M) times ~1.5
    se = 1.5 * np.std(sample) / math.sqrt(sample.size)
    assert abs(est - mixture_iqm(LAM)) < 4 * se
    # and the reference is not the untrimmed mean (3.5 / 3)
    assert abs(mixture_iqm(LAM) - LAM.mean()) > 0.3


def test_stratified_bootstrap_interval_covers_the_true_iqm_and_the_test_has_power():
    """R data sets of 20 runs x 3 missions: the 95 % interval covers the mixture IQM at a
    rate within 3 binomial SE of 0.95; the same intervals shrunk to half width do not."""
    truth = mixture_iqm(LAM)
    rng = np.random.default_rng(2024)
    reps, n_runs, resamples = 200, 20, 400
    hits = half_hits = 0
    for _ in range(reps):
        x = rng.exponential(LAM, size=(n_runs, LAM.size))
        point, ci = interval_estimates({"x": x}, _iqm, int(rng.integers(2**32)), resamples, 0.95)
        lo, hi = ci["x"][:, 0]
        c = float(point["x"][0])
        assert lo <= c <= hi
        hits += lo <= truth <= hi
        half_hits += c - (c - lo) / 2 <= truth <= c + (hi - c) / 2
    se = math.sqrt(0.95 * 0.05 / reps)
    assert abs(hits / reps - 0.95) < 3 * se, hits / reps
    assert abs(half_hits / reps - 0.95) > 3 * se, half_hits / reps  # power: too narrow fails


def _brute_poi(x: np.ndarray, y: np.ndarray) -> float:
    per = []
    for m in range(x.shape[1]):
        wins = sum(
            1.0 if a > b else 0.5 if a == b else 0.0 for a, b in itertools.product(x[:, m], y[:, m])
        )
        per.append(wins / (x.shape[0] * y.shape[0]))
    return float(np.mean(per))


def test_probability_of_improvement_equals_a_pairwise_count():
    x = np.array([[0.2, 0.5], [0.4, 0.1], [0.4, 0.9]])
    y = np.array([[0.4, 0.1], [0.0, 0.7]])
    # mission 0: pairs (0.2,0.4)=0 (0.2,0)=1 (0.4,0.4)=.5 (0.4,0)=1 (0.4,0.4)=.5 (0.4,0)=1 -> 4/6
    # mission 1: (0.5,.1)=1 (.5,.7)=0 (.1,.1)=.5 (.1,.7)=0 (.9,.1)=1 (.9,.7)=1 -> 3.5/6
    expected = (4 / 6 + 3.5 / 6) / 2
    assert probability_of_improvement(x, y) == pytest.approx(expected, abs=1e-12)
    assert pairwise_improvement(x, y)[0] == pytest.approx(expected, abs=1e-12)
    assert probability_of_improvement(x, x) == pytest.approx(0.5)
    rng = np.random.default_rng(0)
    for _ in range(25):  # integer scores: many ties
        a = rng.integers(0, 4, size=(rng.integers(1, 5), 3)).astype(float)
        b = rng.integers(0, 4, size=(rng.integers(1, 5), 3)).astype(float)
        assert probability_of_improvement(a, b) == pytest.approx(_brute_poi(a, b), abs=1e-12)
        assert pairwise_improvement(a, b)[0] == pytest.approx(_brute_poi(a, b), abs=1e-12)


def _table(nan_mission: str | None = None) -> ScoreTable:
    t = ScoreTable()
    rng = np.random.default_rng(5)
    for s in ("b_gp_current", "d_strong_currents"):
        for m in ("m1", "m2", "m3"):
            t.add((s, "HJB", 0, m), 0.0, "synthetic")
            t.add((s, "oracle", 0, m), 1.0, "synthetic")
            for seed in range(5):
                t.add((s, "PPO-paper", seed, m), float(rng.normal(0.5, 0.3)), "synthetic")
            for seed in range(3):
                v = math.nan if (s, m) == ("d_strong_currents", nan_mission) else rng.normal(0, 0.3)
                t.add((s, "SAC-paper", seed, m), float(v), "synthetic")
    return t


def test_point_estimates_are_the_pooled_statistics():
    table = _table()
    res = aggregate(table, 3, reps=50, profile_reps=20)
    s = res.settings[0]
    x = table.matrix(s.setting, "PPO-paper", s.missions)
    by = {(e.agent, e.metric): e for e in s.estimates + s.improvement}
    k = int(0.25 * x.size)  # the 25 % cut off each end
    assert by[("PPO-paper", "iqm")].estimate == pytest.approx(np.sort(x.ravel())[k:-k].mean())
    assert by[("PPO-paper", "mean")].estimate == pytest.approx(x.mean())
    assert by[("PPO-paper", "median")].estimate == pytest.approx(np.median(x.mean(axis=0)))
    gap = 1 - np.minimum(x, 1).mean()
    assert by[("PPO-paper", "optimality_gap")].estimate == pytest.approx(gap)
    assert by[("PPO-paper", "probability_of_improvement")].estimate == pytest.approx(
        float(np.mean(x > 0))
    )
    assert by[("HJB", "iqm")].estimate == 0.0 and by[("oracle", "iqm")].estimate == 1.0
    frac, lo, hi = s.profiles["PPO-paper"]
    np.testing.assert_allclose(frac, [(x > tau).mean() for tau in s.taus])
    assert np.all(lo <= frac + 1e-12) and np.all(frac <= hi + 1e-12)


def test_aggregate_is_reproducible_from_its_seed_and_leaves_numpys_global_stream():
    table = _table()
    np.random.seed(99)  # noqa: NPY002  (the global stream rliable draws from)
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = aggregate(table, 11, reps=200, profile_reps=20)
    after = np.random.get_state()[1]  # noqa: NPY002
    b = aggregate(table, np.random.default_rng(11), reps=200, profile_reps=20)
    c = aggregate(table, 12, reps=200, profile_reps=20)
    np.testing.assert_array_equal(before, after)
    key = lambda r: [(e.ci_low, e.ci_high) for s in r.settings for e in s.estimates]  # noqa: E731
    assert key(a) == key(b)
    assert key(a) != key(c)


def test_a_mission_with_an_unavailable_score_is_left_out_of_its_setting():
    res = aggregate(_table(nan_mission="m2"), 0, reps=50, profile_reps=20)
    by = {s.setting: s for s in res.settings}
    assert by["d_strong_currents"].missions == ["m1", "m3"]
    assert by["d_strong_currents"].excluded == ["m2"]
    assert by["b_gp_current"].excluded == []


def test_missing_blind_agent_and_bad_parameters_are_named():
    t = ScoreTable()
    t.add(("b", "PPO", 0, "m"), 0.3, "x.csv")
    with pytest.raises(ValueError, match="blind agent 'HJB'"):
        aggregate(t, 0, reps=50, profile_reps=20)
    with pytest.raises(ValueError, match="reps"):
        aggregate(_table(), 0, reps=5)
    with pytest.raises(ValueError, match="rng"):
        aggregate(_table(), -1)
    with pytest.raises(ValueError, match="settings"):
        aggregate(_table(), 0, settings=["nope"])


def test_files_are_written_atomically_and_not_replaced_without_force(tmp_path):
    table = _table(nan_mission="m3")
    res = aggregate(table, 0, reps=100, profile_reps=20)
    paths = write_aggregate(res, table, tmp_path)
    for name in ("aggregate.md", "aggregate.csv", "profiles.csv", "aggregate_scores.csv",
                 "aggregate.json", "b_gp_current_intervals.png", "b_gp_current_profiles.png",
                 "d_strong_currents_improvement.png"):  # fmt: skip
        assert (tmp_path / name).is_file(), name
    for p in tmp_path.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))
    with open(paths["csv"], newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * (4 * 4 + 3)  # per setting 4 agents x 4 metrics + 3 P(X > HJB)
    iqm = {(r["setting"], r["agent"]): r for r in rows if r["metric"] == "iqm"}
    assert float(iqm[("b_gp_current", "HJB")]["estimate"]) == 0.0
    md = paths["table"].read_text()
    assert "## Setting `d_strong_currents`" in md and "left out" in md and "`m3`" in md
    info = json.loads(paths["json"].read_text())
    assert info["settings"]["d_strong_currents"]["excluded"] == ["m3"]
    assert info["reps"] == 100 and info["rliable"] == _rliable.version()
    again = read_table_csv(paths["scores"])  # the per-seed table reads back
    assert set(again.scores) == set(table.scores)
    with pytest.raises(ValueError, match="aggregate.*exists.*force"):
        write_aggregate(res, table, tmp_path)
    write_aggregate(res, table, tmp_path, force=True, plots=False)


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_table_csv_errors_name_the_file_and_column(tmp_path):
    with pytest.raises(ValueError, match=r"bad\.csv: missing column\(s\) \['score'\]"):
        read_table_csv(_write(tmp_path / "bad.csv", "setting,agent,seed,mission\nb,A,0,m\n"))
    with pytest.raises(ValueError, match="line 2: seed must be an integer"):
        read_table_csv(_write(tmp_path / "s.csv", "setting,agent,seed,mission,score\nb,A,x,m,1\n"))
    with pytest.raises(ValueError, match="line 3, column 'score'"):
        read_table_csv(_write(tmp_path / "v.csv",
                              "setting,agent,seed,mission,score\nb,A,0,m,1\nb,A,1,m,abc\n"))  # fmt: skip
    with pytest.raises(ValueError, match="column 'mission' is blank"):
        read_table_csv(_write(tmp_path / "e.csv", "setting,agent,seed,mission,score\nb,A,0,,1\n"))
    one = _write(tmp_path / "one.csv", "setting,agent,seed,mission,score\nb,A,0,m,0.5\n")
    two = _write(tmp_path / "two.csv", "setting,agent,seed,mission,score\nb,A,0,m,0.7\n")
    assert math.isnan(read_table_csv(_write(tmp_path / "n.csv",
                      "setting,agent,seed,mission,score\nb,A,0,m,\n")).scores[("b", "A", 0, "m")])  # fmt: skip
    assert exit_status(["aggregate", "--table", str(one), "--table", str(two), "--out",
                           str(tmp_path / "o")]) == 2  # fmt: skip
    t = ScoreTable()
    t.add(("b", "A", 0, "m"), 0.5, "one.csv")
    with pytest.raises(ValueError, match="0.5.*one.csv.*0.7.*two.csv"):
        t.add(("b", "A", 0, "m"), 0.7, "two.csv")
    t.add(("b", "A", 1, "m2"), 0.5, "one.csv")
    with pytest.raises(ValueError, match="seed 0 has no score on mission 'm2'"):
        t.matrix("b", "A", ["m", "m2"])


def test_report_folder_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="no summary.json"):
        read_report(tmp_path)
    (tmp_path / "summary.json").write_text(json.dumps({"missions": {"m": [[0, 0], [1, 1]]}}))
    with pytest.raises(ValueError, match="no scores.csv"):
        read_report(tmp_path)
    _write(tmp_path / "scores.csv", "setting,mission,agent,score\nb,m,A,0.1\n")
    with pytest.raises(ValueError, match=r"scores\.csv: missing column\(s\) \['available'\]"):
        read_report(tmp_path)
    _write(tmp_path / "scores.csv",
           "setting,mission,agent,available,score\nb,all,A-s1,True,0.4\nb,m,A-s1,True,0.3\n"
           "b,m,A-s2,False,\nb,m,HJB,True,0.0\n")  # fmt: skip
    t = read_report(tmp_path)
    assert t.scores[("b", "A", 1, "m")] == 0.3 and math.isnan(t.scores[("b", "A", 2, "m")])
    assert set(t.agents("b")) == {"A", "HJB"} and ("b", "A", 1, "all") not in t.scores
    _write(tmp_path / "scores.csv", "setting,mission,agent,available,score\nb,m,A,maybe,0.1\n")
    with pytest.raises(ValueError, match="line 2: column 'available'"):
        read_report(tmp_path)


def test_cli_writes_the_files_and_reports_bad_input_in_one_line(tmp_path, capsys):
    path = tmp_path / "table.csv"
    path.write_text(_table().to_csv(), encoding="utf-8")
    out = tmp_path / "agg"
    args = ["--table", str(path), "--out", str(out), "--reps", "50", "--profile-reps", "20"]
    assert exit_status(["aggregate", *args]) == 0
    assert (out / "aggregate.md").is_file() and (out / "d_strong_currents_profiles.png").is_file()
    capsys.readouterr()
    assert exit_status(["aggregate", *args]) == 2  # exists, no --force
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert exit_status(["aggregate", *args, "--force", "--no-plots"]) == 0
    assert exit_status(["aggregate", "--table", str(path)]) == 2
    assert exit_status(["aggregate", str(tmp_path / "missing")]) == 2
    # the agent scoring 0 is --reference (issue 18: "blind" also names the blind HJB law);
    # its old name --blind still works
    for flag in ("--reference", "--blind"):
        capsys.readouterr()
        assert exit_status(["aggregate", *args, "--force", "--no-plots", flag, "nobody"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "'nobody'" in err, (flag, err)
    assert exit_status(["aggregate", *args, "--force", "--no-plots", "--reference", "HJB"]) == 0


# -- multi-seed: two PPO "seeds" -> per-seed evaluations (a real sweep) -> the table
MISSION = {"short": [[-121.925, 36.5], [-122.25, 36.3], [-122.0, 36.1]]}
#: Cheap stand-ins: a sluggish heading law as the blind agent (slow, but it completes the
#: mission, so the headroom is clearly positive on 12 episodes), the privileged
#: current-compensating law as the oracle (both built by their specs, as the real ones).
BLIND = {"fn": "baselines.classical:HeadingLawAgent", "kwargs": {"k": 0.08}}
ORACLE = {"fn": "baselines.classical:CurrentCompensatingAgent"}


def _train_tiny_runs(root: Path) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    import auv_gym  # noqa: F401

    for seed in (0, 1):
        run = root / f"ppo-tiny-s{seed}"
        run.mkdir(parents=True)
        model = PPO("MlpPolicy", gym.make("AUVWaypoint-v0"), n_steps=64, batch_size=32,
                    n_epochs=1, seed=seed, device="cpu")  # fmt: skip
        model.learn(128)
        model.save(run / "model.zip")


def _episode_costs(report: Path, agent: str, column: str = "mission_cost") -> np.ndarray:
    """Per-episode costs of ``agent`` (the benchmark's mission cost, the score's basis)."""
    with open(report / "episodes.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["agent"] == agent]
    return np.array([float(r[column]) for r in sorted(rows, key=lambda r: int(r["episode"]))])


def test_multiseed_evaluates_each_seed_on_common_noise_and_aggregates(tmp_path):
    from baselines.aggregate import discover_runs, run_multiseed, seed_table

    _train_tiny_runs(tmp_path / "runs")
    models = discover_runs([tmp_path / "runs"])
    assert list(models) == ["ppo-tiny-s0", "ppo-tiny-s1"]
    out = tmp_path / "multiseed"
    opts = {"settings": ["d_strong_currents"], "episodes": 12, "missions": MISSION,
            "blind": BLIND, "oracle": ORACLE}  # fmt: skip
    table = run_multiseed(models, out, log=None, **opts)
    reports = [out / "reports" / name for name in models]
    blind = [_episode_costs(r, "HJB") for r in reports]
    oracle = [_episode_costs(r, "oracle") for r in reports]
    np.testing.assert_array_equal(blind[0], blind[1])  # common random numbers across seeds
    np.testing.assert_array_equal(oracle[0], oracle[1])
    assert blind[0].mean() - oracle[0].mean() > 0
    for seed, r in enumerate(reports):  # score = (C_b - C_a) / (C_b - C_o), one mission
        agent = _episode_costs(r, f"ppo-tiny-s{seed}")
        expected = (blind[0].mean() - agent.mean()) / (blind[0].mean() - oracle[0].mean())
        got = table.scores[("d_strong_currents", "ppo-tiny", seed, "short")]
        assert got == pytest.approx(expected, rel=1e-9)
    # The two seeds' models really differ (their failures may all pay the same charge, so
    # compare the raw eq.-9 costs of their episodes).
    raw = [_episode_costs(r, f"ppo-tiny-s{seed}", "cost") for seed, r in enumerate(reports)]
    assert not np.array_equal(raw[0], raw[1])
    assert table.seeds("d_strong_currents", "ppo-tiny") == [0, 1]
    mtimes = {p: p.stat().st_mtime_ns for p in out.glob("*.json")}
    assert set(seed_table(out).scores) == set(run_multiseed(models, out, log=None, **opts).scores)
    assert {p: p.stat().st_mtime_ns for p in mtimes if p.name != "failures.json"} == {
        p: t for p, t in mtimes.items() if p.name != "failures.json"
    }  # finished: skipped
    assert exit_status(["aggregate", str(out), "--out", str(tmp_path / "agg"), "--reps", "50",
                           "--profile-reps", "20"]) == 0  # fmt: skip
    rows = list(csv.DictReader(open(tmp_path / "agg" / "aggregate.csv", newline="")))
    iqm = {r["agent"]: r for r in rows if r["metric"] == "iqm"}
    assert int(iqm["ppo-tiny"]["n_runs"]) == 2 and float(iqm["oracle"]["estimate"]) == 1.0


def test_run_folders_and_models_are_checked(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import SAC

    import auv_gym  # noqa: F401
    from baselines.aggregate import discover_runs, model_agent

    run = tmp_path / "sac-paper-s2"
    run.mkdir()
    SAC("MlpPolicy", gym.make("AUVWaypoint-v0"), buffer_size=100, seed=0).save(run / "model.zip")
    assert discover_runs([run]) == {"sac-paper-s2": run / "model.zip"}
    agent = model_agent("sac-paper-s2", run / "model.zip")
    assert agent.obs_mode == "paper" and agent.description.startswith("SAC")
    # No record and a name that says nothing (auv-gym score's case): the zip says SAC.
    plain = tmp_path / "policy.zip"
    (run / "model.zip").replace(plain)
    agent = model_agent("policy", plain)
    assert agent.description.startswith("SAC") and type(agent.build(None)) is SAC
    plain.replace(run / "model.zip")
    (run / "model.json").write_text(json.dumps({"algo": "td3"}))
    with pytest.raises(ValueError, match=r"model\.zip: cannot load an SB3 TD3 model"):
        model_agent("sac-paper-s2", run / "model.zip")
    bad = tmp_path / "nosuffix"
    bad.mkdir()
    (bad / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="nosuffix is not named '<agent>-s<seed>'"):
        discover_runs([tmp_path])
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="empty holds no run folder"):
        discover_runs([tmp_path / "empty"])
    with pytest.raises(ValueError, match="no model file"):
        model_agent("ppo-x-s0", tmp_path / "missing.zip")


def test_rliable_import_leaves_pandas_decorator_as_it_was():
    import pandas.util._decorators as decorators

    before = decorators.deprecate_kwarg
    library, metrics, plot_utils = _rliable.load()
    assert decorators.deprecate_kwarg is before
    assert callable(library.get_interval_estimates) and callable(metrics.aggregate_iqm)


def test_grouped_multiseed_gives_each_seed_the_scores_of_its_own_evaluation(tmp_path):
    """One evaluation holding every seed (blind HJB and oracle once) gives each seed the
    same per-mission scores as evaluating the seeds one by one (common random numbers)."""
    from baselines.aggregate import discover_runs, run_multiseed

    _train_tiny_runs(tmp_path / "runs")
    models = discover_runs([tmp_path / "runs"])
    opts = {"settings": ["d_strong_currents"], "episodes": 12, "missions": MISSION,
            "blind": BLIND, "oracle": ORACLE}  # fmt: skip
    alone = run_multiseed(models, tmp_path / "alone", log=None, **opts)
    grouped = run_multiseed(models, tmp_path / "grouped", log=None, group=True, **opts)
    assert [p.name for p in (tmp_path / "grouped" / "reports").iterdir()] == ["ppo-tiny"]
    mine = {k: v for k, v in grouped.scores.items() if k[1] == "ppo-tiny"}
    assert set(mine) == {k for k in alone.scores if k[1] == "ppo-tiny"} and len(mine) == 2
    for key, score in mine.items():
        assert score == pytest.approx(alone.scores[key], rel=1e-12)
    # both seeds are in the one report, as different agents (their raw eq.-9 costs differ)
    report = tmp_path / "grouped" / "reports" / "ppo-tiny"
    raw = [_episode_costs(report, f"ppo-tiny-s{seed}", "cost") for seed in (0, 1)]
    assert raw[0].size == 12 and not np.array_equal(raw[0], raw[1])
