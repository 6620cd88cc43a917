"""The benchmark's oracle tier in the evaluation harness: the oracle beats every other agent
on the evaluation missions (paired on common noise), solves only the legs of the episodes
that count, and an agent restricted to some settings is reported only there."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from baselines.evaluation import (
    FIG6_SETTINGS,
    STRONG_CURRENTS,
    Agent,
    evaluate,
    leading_legs,
    shipped_missions,
    summarize,
)
from baselines.evaluation.agents import Predictor
from baselines.evaluation.report import load_evaluation, write_report

MODELS = Path(__file__).resolve().parents[1] / "baselines" / "models"
#: A coarse, fast oracle resolution (the default is h = 0.025, 64 headings).
COARSE: dict[str, Any] = {"h": 0.05, "n_theta": 32}


def _paired_z(ev, agent: str, other: str, setting: str) -> tuple[float, float]:
    """Stratified mean over missions of the per-episode differences ``agent - other``
    and its standard error (each mission a stratum, episodes paired on common noise)."""
    cost = {(r.agent, r.mission, r.episode): r.cost for r in ev.episodes if r.setting == setting}
    means, variances = [], []
    for m in ev.missions_of(agent):
        d = np.array([cost[(agent, m, e)] - cost[(other, m, e)] for e in range(ev.n_episodes)])
        means.append(d.mean())
        variances.append(d.var(ddof=1) / d.size)
    return float(np.mean(means)), math.sqrt(sum(variances)) / len(means)


@pytest.fixture
def one_torch_thread() -> Iterator[None]:
    """Small MLP forward passes are fastest on one thread (and the machine is shared)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.mark.usefixtures("one_torch_thread")
def test_the_oracle_beats_every_other_agent_on_the_evaluation_missions(tmp_path: Path) -> None:
    """The first leg of each shipped SA mission, GP currents at RMS 0.8 v, one fixed current
    placement per mission, 32 episodes of common noise: the oracle's mean cost is below the
    blind HJB's, both classical laws' and every shipped PPO model's (the patch model trained
    at 0.8 v included, the closest: about 4 SE) by more than 3 paired standard errors. It solves each (mission, leg) once, and nothing for the episodes that
    autoresets start after a sub-environment's counted episode."""
    missions = leading_legs(shipped_missions(), 1)
    agents: dict[str, Agent] = {
        "HJB": Agent.hjb(),
        "heading-law": Agent.heading_law(),
        "compensating": Agent.compensating(),
        **{
            f"PPO-{p.stem[4:]}": Agent.ppo(f"PPO-{p.stem[4:]}", p)
            for p in sorted(MODELS.glob("ppo_*.zip"))
        },  # fmt: skip
        "oracle": Agent.oracle(cache=True, cache_dir=tmp_path, **COARSE),
    }
    assert {"PPO-paper", "PPO-extended"} <= set(agents)
    ev = evaluate(agents, missions, [STRONG_CURRENTS], 32, 3, progress=False, fixed_current=True)
    oracle = agents["oracle"].build(STRONG_CURRENTS.config(ev.base_config))
    assert oracle.solves == len(missions) == len(list(tmp_path.glob("leg-*.npz")))  # type: ignore[attr-defined]
    assert {r.placement for r in ev.episodes if r.mission == next(iter(missions))} == {
        ev.placements[(STRONG_CURRENTS.name, next(iter(missions)))]
    }
    for other in agents:
        if other != "oracle":
            mean, se = _paired_z(ev, "oracle", other, STRONG_CURRENTS.name)
            assert mean < -3.0 * se, (other, mean, se)


class Pursuit:
    """``u = clip(3 phi)`` on the paper observation (a cheap stand-in agent)."""

    def predict(
        self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:  # fmt: skip
        return np.clip(3.0 * obs[:, 1:2], -1, 1).astype(np.float32), state


class Counting(Pursuit):
    """Pursuit that records the masks ``set_active`` is given."""

    def __init__(self) -> None:
        self.masks: list[np.ndarray] = []

    def set_active(self, mask: np.ndarray) -> None:
        self.masks.append(np.array(mask))


def test_set_active_gets_the_mask_of_the_first_episodes_still_running() -> None:
    hop, sq = np.array([[1.0, 1.0], [1.2, 1.1]]), np.array([[0.0, 0.0], [0.6, 0.0], [0.6, 0.6]])
    agent = Counting()
    ev = evaluate({"p": Agent.fixed("p", agent, "paper")}, {"hop": hop, "sq": sq},
                  FIG6_SETTINGS[:1], 3, 1, progress=False)  # fmt: skip
    masks = np.array(agent.masks)  # (steps, 6): hop's 3 episodes, then sq's 3
    assert masks[0].all() and masks.shape[1] == 6
    assert (np.diff(masks.astype(int), axis=0) <= 0).all()  # once done, never active again
    steps = masks.sum(axis=0)  # steps each sub-env was active = its episode's steps
    for i, r in enumerate(sorted(ev.episodes, key=lambda r: (r.mission != "hop", r.episode))):
        assert steps[i] == round(r.mission_time / ev.base_config.dt)


def test_an_agent_restricted_to_some_settings_is_reported_only_there(tmp_path: Path) -> None:
    setting_a, setting_b = FIG6_SETTINGS[0], FIG6_SETTINGS[1]
    missions = {"hop": np.array([[1.0, 1.0], [1.3, 1.2]])}
    agents: dict[str, Agent | Predictor] = {
        "HJB": Agent.fixed("HJB", Pursuit(), "paper"),
        "oracle": Agent.heading_law("oracle", k=6.0),
    }
    ev = evaluate(agents, missions, [setting_a, setting_b], 4, 0, progress=False,
                  agent_settings={"oracle": [setting_b.name]})  # fmt: skip
    assert {r.setting for r in ev.episodes if r.agent == "oracle"} == {setting_b.name}
    assert not ev.runs("oracle", setting_a.name) and ev.runs("HJB", setting_a.name)
    summary = summarize(ev)
    assert {g.setting for g in summary.groups if g.agent == "oracle"} == {setting_b.name}
    assert {p.setting for p in summary.paired if p.agent == "oracle"} == {setting_b.name}
    assert {s.setting for s in summary.scores} == {setting_b.name}
    write_report(ev, tmp_path, figures=True, echo=False, extra={"notes": ["A note."]})
    table = (tmp_path / "table.md").read_text()
    assert f"`oracle` ran only in the settings {setting_b.label}." in table and "A note." in table
    back = load_evaluation(tmp_path)
    assert back.agent_settings == {"oracle": [setting_b.name]}
    for bad, match in (({"x": ["a_no_current"]}, "not an agent"),
                       ({"oracle": ["zz"]}, "unknown setting"), ({"oracle": []}, "non-empty")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            evaluate(agents, missions, [setting_a], 1, 0, progress=False, agent_settings=bad)
