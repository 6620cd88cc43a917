"""The benchmark's mission cost: a failed mission (lost or time limit) is charged a fixed
cost above any completed one's, so that failing never scores; the rates beside the score."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from auv_gym.config import AUVConfig
from auv_gym.dynamics import wrap_angle
from baselines.evaluation import (
    STRONG_CURRENTS,
    Agent,
    EpisodeRecord,
    evaluate,
    leading_legs,
    shipped_missions,
    summarize,
    write_report,
)
from baselines.evaluation.records import failure_cost, mission_cost

#: A coarse, fast oracle resolution (the default is h = 0.025, 64 headings).
COARSE: dict[str, Any] = {"h": 0.05, "n_theta": 32, "cache": False}


def test_the_failure_charge_in_closed_form() -> None:
    """(1 + eps) T_max + boundary_penalty, T_max = time_per_leg * legs or max_time."""
    cfg = AUVConfig()
    assert failure_cost(cfg, 4) == pytest.approx((1 + 0.1) * 60.0 * 3 + 100.0)
    assert failure_cost(cfg, 2) == pytest.approx(1.1 * 60.0 + 100.0)
    other = AUVConfig(max_time=25.0, epsilon=0.5, boundary_penalty=7.0)
    assert failure_cost(other, 9) == pytest.approx(1.5 * 25.0 + 7.0)
    # Above the dearest completed mission: full control |u| = 1 until just before T_max.
    dearest = (1 + 0.5) * 25.0
    assert failure_cost(other, 9) > dearest
    assert mission_cost(12.5, True, 99.0) == 12.5 and mission_cost(12.5, False, 99.0) == 99.0
    rec = EpisodeRecord("a", "s", "m", 0, 0, 1, 70.0, 66.2, 60.0, 6.2, 0.0, 0, False, False,
                        True, [math.nan], failure_cost=166.0)  # fmt: skip
    assert rec.mission_cost == 166.0 and rec.cost == 66.2


class _Flee:
    """The reviewer's fleeing policy: turn away from the target, ``u = clip(3 wrap(phi - pi))``."""

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        o = np.atleast_2d(np.asarray(obs, dtype=np.float64))
        u = np.clip(3.0 * wrap_angle(o[:, 1] - np.pi), -1.0, 1.0).astype(np.float32)[:, None]
        return (u[0] if np.ndim(obs) == 1 else u), state


def _by_hand(ev: Any, agent: str, setting: str, key: str) -> list[np.ndarray]:
    """Per mission, the agent's episodes' ``key`` (``"mission"``: cost or charge by hand)."""
    cfg = next(s for s in ev.settings if s.name == setting).config(ev.base_config)
    out = []
    for m in ev.missions:
        recs = sorted((r for r in ev.episodes if (r.agent, r.setting, r.mission) ==
                       (agent, setting, m)), key=lambda r: r.episode)  # fmt: skip
        legs = len(ev.missions[m]) - 1
        charge = (1 + cfg.epsilon) * cfg.time_per_leg * legs + cfg.boundary_penalty
        vals = [r.cost if (key == "raw" or r.reached_all) else charge for r in recs]
        out.append(np.array(vals))
    return out


def _score(b: list[np.ndarray], o: list[np.ndarray], a: list[np.ndarray]) -> float:
    num = np.mean([np.mean(x - y) for x, y in zip(b, a, strict=True)])
    den = np.mean([np.mean(x - y) for x, y in zip(b, o, strict=True)])
    return float(num / den)


def test_fleeing_scores_below_zero_and_completing_agents_keep_their_score(
    tmp_path: Path,
) -> None:
    """First legs of the shipped SA missions in the strong currents (d), 24 episodes of
    common noise, one fixed placement per mission. The fleeing policy is lost or timed out
    and its score, recomputed by hand from the episodes with the failure charge, is below
    0. Every episode of the blind HJB, the compensating law and the oracle completes, and
    the compensating law's score equals the one from their raw eq.-9 costs."""
    missions = leading_legs(shipped_missions(), 1)
    agents: dict[str, Any] = {"HJB": Agent.hjb(), "compensating": Agent.compensating(),
                              "flee": Agent.fixed("flee", _Flee(), "paper"),
                              "oracle": Agent.oracle(**COARSE)}  # fmt: skip
    settings = [STRONG_CURRENTS]
    ev = evaluate(agents, missions, settings, 24, 5, progress=False, fixed_current=True)
    summary = summarize(ev)
    scores = {(s.agent, s.setting, s.mission): s for s in summary.scores}
    d = a = STRONG_CURRENTS.name

    flee = [r for r in ev.episodes if r.agent == "flee" and r.setting == d]
    assert not any(r.reached_all for r in flee) and all(r.lost or r.truncated for r in flee)
    got = scores[("flee", d, "all")]
    want = _score(*(_by_hand(ev, x, d, "mission") for x in ("HJB", "oracle", "flee")))
    assert got.available and got.score == pytest.approx(want, rel=1e-9) and want < 0
    assert got.reached_all is not None and got.reached_all.rate == 0.0
    assert got.lost is not None and got.truncated is not None
    assert got.lost.rate + got.truncated.rate == pytest.approx(1.0)

    for x in ("HJB", "compensating", "oracle"):
        assert all(r.reached_all for r in ev.episodes if r.agent == x and r.setting == a), x
    raw = _score(*(_by_hand(ev, x, a, "raw") for x in ("HJB", "oracle", "compensating")))
    sc = scores[("compensating", a, "all")]
    assert sc.available and sc.score == pytest.approx(raw, rel=1e-9)
    assert sc.reached_all is not None and sc.reached_all.rate == 1.0

    write_report(ev, tmp_path, figures=False, echo=False)
    table = (tmp_path / "table.md").read_text(encoding="utf-8")
    assert "mission cost" in table and "time limit" in table and "per-leg optimum" in table
    assert f"{want:.2f} ± " in table
    csv_text = (tmp_path / "episodes.csv").read_text(encoding="utf-8")
    assert "mission_cost" in csv_text.splitlines()[0] and "failure_cost" in csv_text


def test_all_missions_leaves_out_the_first_leg_cuts() -> None:
    """The cuts repeat legs of the full missions: 'all' is the full missions only, unless
    every mission is a cut."""
    from baselines.evaluation import Evaluation
    from baselines.evaluation.missions import is_cut_kind
    from baselines.evaluation.stats import scope_missions

    full = {"sa_a": np.zeros((4, 2)), "sa_b": np.zeros((3, 2))}
    cut = leading_legs({k: v for k, v in shipped_missions().items()}, 2)
    kinds = {"sa_a": "SA-planned", "sa_b": "SA-planned"}
    kinds.update({m: src.kind for m, src in cut.items()})
    assert all(is_cut_kind(k) for m, k in kinds.items() if m in cut)
    assert not is_cut_kind("SA-planned") and not is_cut_kind("random")
    assert is_cut_kind("first 2 legs")
    missions = {**full, **{m: np.asarray(src.waypoints) for m, src in cut.items()}}
    ev = Evaluation(episodes=[], agents=["x"], settings=[STRONG_CURRENTS], missions=missions,
                    n_episodes=1, seed=0, base_config=AUVConfig(), trajectories={},
                    placements={}, wall_time={}, mission_kinds=kinds)  # fmt: skip
    assert scope_missions(ev)["all"] == ["sa_a", "sa_b"]
    ev.missions = {m: missions[m] for m in cut}
    ev.mission_kinds = {m: kinds[m] for m in cut}
    assert scope_missions(ev)["all"] == list(cut)
