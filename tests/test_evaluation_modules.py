"""The evaluation package's pieces: mission sources with explicit kinds, typed results,
privileged agents bound to the env."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from baselines.evaluation import (
    FIG6_SETTINGS,
    MISSIONS_DIR,
    RANDOM,
    SA_PLANNED,
    Agent,
    Interval,
    MissionSource,
    evaluate,
    mean_ci,
    mission_groups,
    random_missions,
    run_batch,
    shipped_missions,
    summarize,
)


class Pursuit:
    """``u = clip(3 phi)`` on the paper observation."""

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        return np.clip(3.0 * obs[:, 1:2], -1, 1).astype(np.float32), state


class Privileged:
    """Pursuit in the world frame: ``u = clip(3 phi)`` with ``phi`` computed from the bound
    env's world state and missions, ignoring the observation. Refuses to act unbound."""

    def __init__(self) -> None:
        self.bound: list[list[np.ndarray]] = []
        self.env: Any = None

    def bind(self, env: Any) -> None:
        self.env = env
        self.bound.append([env.mission_waypoints(i) for i in range(env.num_envs)])

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        if self.env is None:
            raise RuntimeError("predict before bind")
        w = self.env.world_state()
        wps = self.bound[-1]
        tx = np.array([wp[min(k, len(wp) - 1), 0] for wp, k in zip(wps, w.target, strict=True)])
        ty = np.array([wp[min(k, len(wp) - 1), 1] for wp, k in zip(wps, w.target, strict=True)])
        phi = np.angle(np.exp(1j * (np.arctan2(ty - w.y, tx - w.x) - w.heading)))
        return np.clip(3.0 * phi, -1, 1).astype(np.float32)[:, None], state


HOP = np.array([[1.0, 1.0], [1.4, 1.3]])
SQUARE = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]])


def test_missing_or_empty_missions_folder_is_a_value_error_naming_it(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere"
    with pytest.raises(ValueError, match="nowhere"):
        shipped_missions(missing)
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "manifest.json").write_text("{}")  # the manifest alone is not a mission
    with pytest.raises(ValueError, match="empty.*no mission"):
        shipped_missions(empty)
    a_file = tmp_path / "file.json"
    a_file.write_text("{}")
    with pytest.raises(ValueError, match="file.json"):
        shipped_missions(a_file)


def test_shipped_missions_carry_their_kind_from_the_planning_method(tmp_path: Path) -> None:
    shipped = shipped_missions()
    assert shipped and all(m.kind == SA_PLANNED for m in shipped.values())
    name = sorted(p.stem for p in MISSIONS_DIR.glob("sa_*.json"))[0]
    data = json.loads((MISSIONS_DIR / f"{name}.json").read_text())
    np.testing.assert_array_equal(shipped[name].waypoints, data["waypoints"])
    # The kind comes from the record, not the file name: a greedy plan named sa_* is not SA.
    shutil.copy(MISSIONS_DIR / f"{name}.json", tmp_path / "sa_a.json")
    data["method"] = "greedy"
    (tmp_path / "sa_b.json").write_text(json.dumps(data))
    kinds = {k: m.kind for k, m in shipped_missions(tmp_path).items()}
    assert kinds == {"sa_a": SA_PLANNED, "sa_b": "greedy-planned"}
    assert all(m.kind == RANDOM for m in random_missions(2, 0).values())


def test_report_groups_follow_the_explicit_kind_not_the_name() -> None:
    # Names that the old prefix rule would have put in the other group.
    missions = {
        "sa_hop": MissionSource(HOP, RANDOM),
        "random_square": MissionSource(SQUARE, SA_PLANNED),
        "plain": HOP + 0.5,  # no kind: in no group
    }
    ev = evaluate({"p": Agent.fixed("p", Pursuit(), "paper")}, missions, FIG6_SETTINGS[:1], 2,
                  0, progress=False)  # fmt: skip
    assert ev.mission_kinds == {"sa_hop": RANDOM, "random_square": SA_PLANNED, "plain": ""}
    summary = summarize(ev)
    assert summary.mission_groups == {RANDOM: ["sa_hop"], SA_PLANNED: ["random_square"]}
    by_scope = {g.mission: g for g in summary.groups}
    assert by_scope[f"group:{RANDOM}"].cost == by_scope["sa_hop"].cost
    assert by_scope[f"group:{SA_PLANNED}"].n == 2
    assert summary.to_dict()["mission_kinds"]["plain"] == ""
    # A group holding every mission is no group; plain names keep the legacy prefix rule.
    assert mission_groups({"a": RANDOM, "b": RANDOM}) == {}
    assert mission_groups(["sa_1", "random_1", "x"]) == {SA_PLANNED: ["sa_1"], RANDOM: ["random_1"]}


def test_results_are_typed_and_still_readable_by_key() -> None:
    c = mean_ci([1.0, 2.0, 4.0])
    assert isinstance(c, Interval)
    assert c.mean == c["mean"] == pytest.approx(7 / 3)
    assert c.ci_low == pytest.approx(c.mean - c.half_width) and c["n"] == 3
    with pytest.raises(KeyError):
        c["nope"]
    ev = evaluate({"HJB": Agent.fixed("HJB", Pursuit(), "paper"),
                   "q": Agent.fixed("q", Pursuit(), "paper")},
                  {"hop": HOP, "square": SQUARE}, FIG6_SETTINGS[:1], 2, 0, progress=False)  # fmt: skip
    paired = {p.mission: p for p in summarize(ev).paired}
    assert (
        paired["hop"].cost_across_missions is None and "cost_across_missions" not in paired["hop"]
    )
    assert (
        paired["all"].cost_across_missions is not None and "cost_across_missions" in paired["all"]
    )
    assert paired["all"].cost.mean == 0.0 and paired["all"].cost.relative == 0.0
    d = paired["all"].to_dict()
    assert set(d["cost"]) == {"mean", "ci_low", "ci_high", "half_width", "std", "n", "relative",
                              "relative_ci_low", "relative_ci_high"}  # fmt: skip
    assert (
        "mission_time_across_missions" in d
        and "cost_across_missions" not in paired["hop"].to_dict()
    )


def test_privileged_agents_are_bound_to_the_batch_env_after_its_reset() -> None:
    from auv_gym.config import AUVConfig

    agent = Privileged()
    missions = [HOP, SQUARE, HOP]
    cfg = AUVConfig(sigma=0.05)
    run = run_batch(agent, cfg, missions, [1, 2, 3])
    assert len(agent.bound) == 1  # once per rollout, with the missions already in place
    for got, want in zip(agent.bound[0], missions, strict=True):
        np.testing.assert_array_equal(got, want)
    # Acting on the live world state is acting on (r, phi): the same episodes as the
    # observation's pursuit, up to the float32 rounding of the observed phi.
    plain = run_batch(Pursuit(), cfg, missions, [1, 2, 3])
    assert run.metrics.reached.tolist() == plain.metrics.reached.tolist() == [1, 2, 1]
    np.testing.assert_allclose(run.metrics.cost, plain.metrics.cost, rtol=0, atol=1e-6)
    # Through evaluate: one bind per (agent, setting) batch.
    evaluate({"priv": Agent.fixed("priv", agent, "paper")}, {"hop": HOP}, FIG6_SETTINGS[:2], 2, 0,
             progress=False)  # fmt: skip
    assert len(agent.bound) == 3
    assert math.isfinite(run.metrics.cost.mean())


def test_an_agent_is_evaluated_under_its_key_not_its_own_name() -> None:
    """``evaluate({"heading": Agent.heading_law()}, ...)`` ran nothing: the job check used
    ``Agent.name`` ("heading-law") while the evaluation's agents were the dict's keys."""
    wp = np.array([[0.0, 0.0], [0.6, 0.0]])
    law = Agent.heading_law()
    assert law.name == "heading-law"
    ev = evaluate({"heading": law}, {"hop": wp}, FIG6_SETTINGS[:1], episodes=2, progress=False)
    assert ev.agents == ["heading"]
    assert [(r.agent, r.mission, r.episode) for r in ev.episodes] == [
        ("heading", "hop", 0), ("heading", "hop", 1)
    ]  # fmt: skip
    assert set(ev.trajectories) == {("heading", FIG6_SETTINGS[0].name, "hop")}
    # The same agent under its own name gives the same episodes (the key is only a name).
    same = evaluate({"heading-law": law}, {"hop": wp}, FIG6_SETTINGS[:1], episodes=2,
                    progress=False)  # fmt: skip
    assert [r.cost for r in ev.episodes] == [r.cost for r in same.episodes]


def test_runs_are_keyed_by_a_typed_key_and_written_as_agent_slash_setting(
    tmp_path: Path,
) -> None:
    from baselines.evaluation import RunKey, TrackKey, load_evaluation, write_report

    wp = np.array([[0.0, 0.0], [0.6, 0.0]])
    setting = FIG6_SETTINGS[0]
    law = Agent.fixed("law", Pursuit(), "paper")
    ev = evaluate({"law": law}, {"hop": wp}, [setting], episodes=2, progress=False)
    assert list(ev.wall_time) == [RunKey("law", setting.name)]
    assert list(ev.trajectories) == [TrackKey("law", setting.name, "hop")]
    assert str(RunKey("law", setting.name)) == f"law/{setting.name}"
    assert RunKey.parse(f"law/{setting.name}") == RunKey("law", setting.name)
    summary = summarize(ev).to_dict()
    assert list(summary["wall_time_s"]) == [f"law/{setting.name}"]
    write_report(ev, tmp_path, figures=False, echo=False)
    back = load_evaluation(tmp_path)
    assert list(back.wall_time) == [RunKey("law", setting.name)]
    assert all(isinstance(k, TrackKey) for k in back.trajectories)
