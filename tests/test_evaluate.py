"""The evaluation harness: common random numbers, consistent outputs, honest intervals."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auv_gym.config import AUVConfig
from baselines.evaluation import (
    FIG6_SETTINGS,
    Agent,
    Setting,
    episode_seeds,
    evaluate,
    load_evaluation,
    mean_ci,
    run_batch,
    stratified_mean_ci,
    summarize,
    wilson_ci,
    write_report,
)

#: Short missions: a few hundred control steps each at the default dt.
MISSIONS = {
    "square": np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]]),
    "hop": np.array([[1.0, 1.0], [1.4, 1.3]]),
}
SMALL_GRID: dict[str, Any] = {"n_r": 40, "n_phi": 32, "n_controls": 21}


class Constant:
    """Always the same turn ``u`` (acts on any observation)."""

    def __init__(self, u: float) -> None:
        self.u = u

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return np.full((len(obs), 1), self.u, dtype=np.float32), state


class Pursuit:
    """Turn towards the target: ``u = clip(3 phi)`` (a simple, decent feedback)."""

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return np.clip(3.0 * obs[:, 1:2], -1, 1).astype(np.float32), state


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))


def _agents() -> dict[str, Agent]:
    return {
        "HJB": Agent.hjb(**SMALL_GRID),
        "pursuit": Agent.fixed("pursuit", Pursuit(), "paper"),
    }


def test_tiny_evaluation_writes_every_output_with_consistent_contents(tmp_path: Path) -> None:
    settings = FIG6_SETTINGS[:2]
    episodes = 3
    ev = evaluate(_agents(), MISSIONS, settings, episodes, seed=5, progress=False)
    out = tmp_path / "report"
    paths = write_report(ev, out, echo=False)
    for name in ("table.md", "episodes.csv", "summary.json", "costs.png", "trajectories.npz",
                 "fig6_square.png", "fig6_hop.png"):  # fmt: skip
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "costs.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(paths) >= {"table", "episodes", "summary", "costs"}

    rows = list(csv.DictReader(open(out / "episodes.csv", encoding="utf-8")))
    assert len(rows) == 2 * len(settings) * len(MISSIONS) * episodes
    summary = json.loads((out / "summary.json").read_text())
    for g in summary["groups"]:
        sel = [r for r in rows if r["agent"] == g["agent"] and r["setting"] == g["setting"]
               and (g["mission"] == "all" or r["mission"] == g["mission"])]  # fmt: skip
        # Over missions: the mean of the per-mission means (equal episodes, so the plain mean).
        assert g["cost"]["mean"] == pytest.approx(np.mean([float(r["cost"]) for r in sel]))
        assert g["lost"]["k"] == sum(r["lost"] == "True" for r in sel)
        for r in sel:  # cost = eq. 9 terms + boundary; legs add up to the mission time
            parts = float(r["cost_time"]) + float(r["cost_control"]) + float(r["cost_boundary"])
            assert float(r["cost"]) == pytest.approx(parts)
            legs = [float(r[k]) for k in r if k.startswith("leg_time_") and r[k]]
            if r["reached_all"] == "True":
                assert sum(legs) == pytest.approx(float(r["mission_time"]))
                assert float(r["cost_time"]) == pytest.approx(float(r["mission_time"]))
    for p in summary["paired"]:
        diffs = []
        for r in rows:
            if (
                r["agent"] == p["agent"]
                and r["setting"] == p["setting"]
                and (p["mission"] == "all" or r["mission"] == p["mission"])
            ):
                ref = next(q for q in rows if q["agent"] == "HJB" and q["setting"] == r["setting"]
                           and q["mission"] == r["mission"] and q["episode"] == r["episode"])  # fmt: skip
                diffs.append(float(r["cost"]) - float(ref["cost"]))
        assert p["cost"]["mean"] == pytest.approx(np.mean(diffs))
        if p["mission"] == "all":  # t over the M = 2 per-mission mean differences, df = 1
            per = [np.mean(diffs[k * episodes : (k + 1) * episodes]) for k in range(2)]
            across = p["cost_across_missions"]
            assert across["mean"] == pytest.approx(np.mean(per))
            half = 12.706204736174707 * np.std(per, ddof=1) / math.sqrt(2)
            assert across["half_width"] == pytest.approx(half)
        else:
            assert "cost_across_missions" not in p
    table = (out / "table.md").read_text()
    for name in ("HJB", "pursuit", *(s.label for s in settings), "square", "hop",
                 "across missions"):  # fmt: skip
        assert name in table

    back = load_evaluation(out)
    assert back.agents == ev.agents and back.n_episodes == episodes
    assert [r.cost for r in back.episodes] == [r.cost for r in ev.episodes]
    assert summarize(back)["groups"] == summarize(ev)["groups"]


def test_identical_agents_give_identical_episodes_and_metrics() -> None:
    hjb = Agent.hjb(**SMALL_GRID)
    twin = Agent("twin", hjb.obs_mode, hjb.build)
    ev = evaluate({"HJB": hjb, "twin": twin}, MISSIONS, FIG6_SETTINGS[1:2], 4, 1, progress=False)
    by = {(r.agent, r.mission, r.episode): r for r in ev.episodes}
    for (agent, m, e), r in by.items():
        if agent != "twin":
            continue
        a, b = vars(r).copy(), vars(by[("HJB", m, e)]).copy()
        a.pop("agent"), b.pop("agent")
        assert a == b
    diff = [p for p in summarize(ev)["paired"] if p["mission"] == "all"][0]["cost"]
    assert diff["mean"] == 0.0 and diff["half_width"] == 0.0
    # ...while the episodes themselves differ (the seeds are not all the same).
    assert len({r.cost for r in ev.episodes}) > 2


def _noise(track: np.ndarray, cfg: AUVConfig) -> np.ndarray:
    """Invert the Euler–Maruyama step (no current): N = (dx - v cos(theta) dt) / (sigma sqrt dt)."""
    x, y, th = track[:, 0], track[:, 1], track[:, 2]
    s = cfg.sigma * math.sqrt(cfg.dt)
    nx = (np.diff(x) - cfg.v * np.cos(th[:-1]) * cfg.dt) / s
    ny = (np.diff(y) - cfg.v * np.sin(th[:-1]) * cfg.dt) / s
    return np.stack([nx, ny], axis=1)


def test_noise_stream_is_the_same_for_different_agents() -> None:
    cfg = AUVConfig(sigma=0.05, n_substeps=1)
    mission = np.array([[0.0, 0.0], [1.5, 0.0]])
    seeds = episode_seeds(3, "line", 2)
    noises = []
    for agent in (Constant(1.0), Constant(-0.3), Pursuit()):
        _, tracks, _ = run_batch(agent, cfg, [mission, mission], seeds, track=(0, 1), stride=1)
        noises.append([_noise(tracks[0], cfg), _noise(tracks[1], cfg)])
    n = min(len(z[0]) for z in noises)
    assert n > 100
    for other in noises[1:]:
        np.testing.assert_allclose(other[0][:n], noises[0][0][:n], atol=1e-6)
    # The recovered increments are standard normal, and another seed gives another stream.
    z = noises[0][0][:n].ravel()
    assert abs(z.mean()) < 4 / math.sqrt(z.size) and abs(z.std() - 1) < 0.1
    assert not np.allclose(noises[0][0][:n], noises[0][1][:n])


def test_episode_seeds_do_not_depend_on_agent_or_setting_but_on_mission() -> None:
    assert episode_seeds(0, "a", 5) == episode_seeds(0, "a", 5)
    assert episode_seeds(0, "a", 5) != episode_seeds(0, "b", 5)
    assert episode_seeds(0, "a", 5) != episode_seeds(1, "a", 5)
    assert len(set(episode_seeds(0, "a", 100))) == 100
    with pytest.raises(ValueError, match="mission"):
        episode_seeds(0, 0, 5)  # type: ignore[arg-type]


def test_episode_seeds_follow_the_mission_name_not_its_position() -> None:
    # The same mission evaluated alone, or after another one, gets the same episodes.
    agent = {"p": Agent.fixed("p", Pursuit(), "paper")}
    both = evaluate(agent, MISSIONS, FIG6_SETTINGS[1:2], 2, 3, progress=False)
    alone = evaluate(agent, {"hop": MISSIONS["hop"]}, FIG6_SETTINGS[1:2], 2, 3, progress=False)
    hop = [vars(r) for r in both.episodes if r.mission == "hop"]
    assert list(MISSIONS).index("hop") == 1 and hop == [vars(r) for r in alone.episodes]
    assert all(r["reached_all"] for r in hop)  # finite leg times: the dicts compare equal
    assert [r["seed"] for r in hop] == episode_seeds(3, "hop", 2)
    key = ("p", FIG6_SETTINGS[1].name, "hop")
    np.testing.assert_array_equal(both.trajectories[key], alone.trajectories[key])


def test_only_the_first_episode_of_a_sub_environment_counts() -> None:
    # A spinning agent never arrives: every episode is truncated at the time limit, once.
    # The limit scales with the mission (the env's default max_time), so "hop" (one short
    # leg) ends first; its autoreset second episode must not add time or cost while
    # "square" runs on. Counting every step of every sub-environment would give "hop" the
    # time of its first episode plus the steps of its second one until "square" ends.
    cfg = AUVConfig()
    out, _, _ = run_batch(Constant(1.0), cfg, [MISSIONS["hop"], MISSIONS["square"]], [1, 2])
    t_hop, t_square = out["time"]
    assert t_hop < t_square  # different time limits: the test can see the autoreset
    np.testing.assert_allclose(out["cost_time"], out["time"])
    np.testing.assert_allclose(out["cost_control"], cfg.epsilon * out["time"], rtol=1e-9)
    assert out["truncated"].all() and not out["lost"].any()


def test_targets_inside_the_start_ball_take_zero_leg_time() -> None:
    # The first target is 0.05 from the start, inside the ball of radius delta = 0.1: it is
    # reached at reset, its leg takes no time and the legs still add up to the mission time.
    mission = np.array([[0.0, 0.0], [0.05, 0.0], [0.8, 0.3]])
    ev = evaluate({"p": Agent.fixed("p", Pursuit(), "paper")}, {"m": mission},
                  FIG6_SETTINGS[:1], 2, 0, progress=False)  # fmt: skip
    for r in ev.episodes:
        assert r.reached_all and r.waypoints_reached == r.n_targets == 2
        assert r.leg_times[0] == 0.0
        assert all(math.isfinite(t) for t in r.leg_times)
        assert sum(r.leg_times) == pytest.approx(r.mission_time)


def test_gp_currents_and_noise_are_common_to_paper_and_extended_observations() -> None:
    # CRN across observation modes: the observation is not part of the draw order, so with
    # the same actions both agents meet the same current placements and fly the same tracks.
    mission = np.array([[0.0, 0.0], [1.0, 0.2], [1.5, 1.0]])
    seeds = episode_seeds(0, "gp", 3)
    res = {}
    for mode in ("paper", "extended"):
        cfg = AUVConfig(current_model="gradient", sigma=0.05, obs_mode=mode, max_time=3.0)
        res[mode] = run_batch(Constant(0.3), cfg, [mission] * 3, seeds, track=(0, 1, 2), stride=1)
    (out_p, tr_p, pl_p), (out_e, tr_e, pl_e) = res["paper"], res["extended"]
    assert pl_p is not None and pl_e is not None
    for a, b in zip(pl_p, pl_e, strict=True):
        np.testing.assert_array_equal(a, b)
    assert len({tuple(p[i].item() for p in pl_p) for i in range(3)}) > 1  # placements vary
    for i in range(3):
        assert len(tr_p[i]) > 50
        np.testing.assert_array_equal(tr_p[i], tr_e[i])
    for key in ("time", "cost_time", "cost_control", "reached"):
        np.testing.assert_array_equal(out_p[key], out_e[key])


def test_lost_episodes_carry_the_boundary_penalty() -> None:
    # No noise, no turning: the vehicle flies straight along its random start heading, so it
    # hits a target 0.45 away only if it starts aimed within asin(delta / 0.45) of it.
    cfg = AUVConfig(r_max=0.6, sigma=0.0)
    mission = np.array([[0.0, 0.0], [0.45, 0.0]])
    out, _, _ = run_batch(Constant(0.0), cfg, [mission] * 12, list(range(12)))
    assert out["lost"].sum() >= 6
    np.testing.assert_array_equal(out["cost_boundary"], 100.0 * out["lost"])
    np.testing.assert_array_equal(out["lost"], out["reached"] == 0)
    # Flying straight out from the start, r grows from 0.45 to r_max = 0.6 at most at speed v.
    lost_t = out["time"][out["lost"]]
    assert np.all(lost_t >= (0.6 - 0.45) / cfg.v - cfg.dt)
    assert np.all(lost_t <= (0.6 + 0.45) / cfg.v + cfg.dt)


def test_mean_ci_covers_the_true_mean_at_the_nominal_rate() -> None:
    rng = np.random.default_rng(0)
    trials, hits = 2000, 0
    for _ in range(trials):
        c = mean_ci(rng.normal(3.0, 2.0, 8))
        hits += c["ci_low"] <= 3.0 <= c["ci_high"]
    se = math.sqrt(0.95 * 0.05 / trials)
    assert abs(hits / trials - 0.95) < 3.5 * se


@pytest.mark.parametrize(("n", "trials"), [(40, 2000), (4, 4000), (2, 4000)])
def test_stratified_interval_covers_the_mean_of_stratum_means(n: int, trials: int) -> None:
    # Unequal strata (sd 0.5 and 3): at n = 2 the normal z would cover only ~0.7-0.8, far
    # outside the tolerance; the Welch-Satterthwaite t is near-exact here. (With equal
    # variances at n = 2 Welch is conservative, ~0.975.)
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(trials):
        c = stratified_mean_ci([rng.normal(0.0, 0.5, n), rng.normal(10.0, 3.0, n)])
        hits += c["ci_low"] <= 5.0 <= c["ci_high"]
    assert abs(hits / trials - 0.95) < 3.5 * math.sqrt(0.95 * 0.05 / trials)


def test_stratified_interval_uses_the_welch_satterthwaite_degrees_of_freedom() -> None:
    from scipy import stats

    a, b = np.array([1.0, 2.0, 4.0]), np.array([10.0, 13.0, 11.0, 17.0, 12.0])
    va, vb = a.var(ddof=1) / 3, b.var(ddof=1) / 5
    df = (va + vb) ** 2 / (va**2 / 2 + vb**2 / 4)
    half = stats.t.ppf(0.975, df) * math.sqrt(va + vb) / 2
    c = stratified_mean_ci([a, b])
    assert c["mean"] == pytest.approx((a.mean() + b.mean()) / 2)
    assert c["half_width"] == pytest.approx(half)
    assert stratified_mean_ci([[1.0, 1.0], [2.0, 2.0]])["half_width"] == 0.0


def test_wilson_interval_matches_the_closed_form() -> None:
    # k = 0: upper bound z^2 / (n + z^2).
    z = 1.959963984540054
    c = wilson_ci(0, 10)
    assert c["ci_low"] == 0.0 and c["ci_high"] == pytest.approx(z * z / (10 + z * z))
    c = wilson_ci(10, 10)
    assert c["ci_high"] == pytest.approx(1.0) and c["ci_low"] == pytest.approx(10 / (10 + z * z))


def test_bad_arguments_are_value_errors() -> None:
    with pytest.raises(ValueError, match="episodes"):
        evaluate(_agents(), MISSIONS, FIG6_SETTINGS[:1], 0, 0, progress=False)
    with pytest.raises(ValueError, match="agents"):
        evaluate({}, MISSIONS, FIG6_SETTINGS[:1], 1, 0, progress=False)
    with pytest.raises(ValueError, match="obs_mode"):
        Agent.fixed("x", Pursuit())
    with pytest.raises(ValueError, match="sigma"):
        Setting("bad", "bad", {"sigma": -1.0}).config(AUVConfig())


def test_cli_evaluate_then_figures_writes_the_report(tmp_path: Path) -> None:
    from baselines.cli import main

    out = tmp_path / "cli"
    main(["evaluate", "--full", "--agents", "HJB", "--max-sa", "1", "--random", "1", "--episodes", "2",
          "--settings", "b", "--out", str(out)])  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run"]["command"].startswith("auv-gym evaluate")
    missions = list(summary["missions"])
    assert len(missions) == 2 and missions[1] == "random_0"
    assert summary["mission_groups"] == {"SA-planned": [missions[0]], "random": ["random_0"]}
    stats = {(g["agent"], g["mission"]): g["cost"]["mean"] for g in summary["groups"]}
    assert stats[("HJB", "group:random")] == stats[("HJB", "random_0")]
    assert stats[("HJB", "all")] == pytest.approx(
        (stats[("HJB", "random_0")] + stats[("HJB", missions[0])]) / 2
    )
    assert "SA-planned missions (1)" in (out / "table.md").read_text()
    for m in missions:
        (out / f"fig6_{m}.png").unlink()
    main(["figures", str(out)])
    assert all((out / f"fig6_{m}.png").is_file() for m in missions)


def test_cli_evaluate_does_not_replace_a_report_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from baselines.cli import main

    out = tmp_path / "rep"
    argv = ["evaluate", "--full", "--agents", "HJB", "--max-sa", "0", "--random", "1", "--episodes", "1",
            "--settings", "a", "--out", str(out)]  # fmt: skip
    main(argv)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert "summary.json" in before and "fig6_random_0.png" in before
    (out / "fig6_old_mission.png").write_bytes(b"a figure of an earlier report")
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:  # refused before any work is done
        main([*argv[:-4], "--episodes", "2", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1 and "--force" in err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != "fig6_old_mission.png"} == (
        before
    )
    main([*argv, "--force"])  # replaced; the old report's extra figure is gone
    names = sorted(p.name for p in out.iterdir())
    assert "fig6_old_mission.png" not in names and "summary.json" in names
    assert json.loads((out / "summary.json").read_text())["run"]["command"].endswith("--force")
    main([*argv[:-2], "--out", str(out / "sub")])  # a fresh folder needs no flag


def test_cli_rejects_a_negative_max_sa(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from baselines.cli import main

    # A user error: argparse style, exit status 2 and one line on stderr naming the flag.
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--full", "--agents", "HJB", "--max-sa", "-1", "--random", "1", "--episodes",
              "1", "--settings", "b", "--out", str(tmp_path / "x")])  # fmt: skip
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "max-sa" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()
