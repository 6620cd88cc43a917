"""The evaluation figures: the cost figure never pools missions of different kinds or leg
counts (a 2-leg cut and its 14-leg mission), and Fig. 6 keeps agents apart from the current's
arrows and the waypoints' circles."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.colors as mcolors
import numpy as np
import pytest

from auv_gym.config import AUVConfig
from baselines.evaluation import FIG6_SETTINGS, Agent, evaluate
from baselines.evaluation.figures import (
    ORACLE_COLOR,
    REFERENCE_COLOR,
    agent_colors,
    cost_figure,
    cost_panels,
    fig6,
    mission_groups_by_legs,
)
from baselines.evaluation.missions import SA_PLANNED, MissionSource, leading_legs
from baselines.evaluation.records import failure_cost

SMALL_GRID: dict[str, Any] = {"n_r": 40, "n_phi": 32, "n_controls": 21}
LONG = np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.4], [0.0, 0.4], [0.0, 0.8]])


class Circling:
    """Always full turn: never reaches a target, so every mission fails at the time limit."""

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        return np.ones((len(obs), 1), dtype=np.float32), state


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory: pytest.TempPathFactory) -> Any:
    mp = pytest.MonkeyPatch()
    mp.setenv("AUV_GYM_CACHE", str(tmp_path_factory.mktemp("cache")))
    missions = {"long": MissionSource(LONG, SA_PLANNED)}
    missions.update(leading_legs(missions, 2))
    agents = {
        "HJB": Agent.hjb(**SMALL_GRID),
        "circling": Agent.fixed("circling", Circling(), "paper"),
    }
    base = AUVConfig(time_per_leg=10.0)
    ev = evaluate(agents, missions, settings=FIG6_SETTINGS[:2], episodes=3, seed=0, progress=False,
                  base_config=base)  # fmt: skip
    mp.undo()
    return ev


def test_missions_are_grouped_by_kind_and_number_of_legs(evaluation: Any) -> None:
    assert mission_groups_by_legs(evaluation) == {
        "SA-planned, 4 legs": ["long"],
        "SA-planned (first 2 legs)": ["long_first2"],
    }


def test_each_cost_panel_holds_one_group_with_its_own_failure_charge(evaluation: Any) -> None:
    panels = cost_panels(evaluation)
    assert len(panels) == 2 * 2  # groups x settings
    for (label, setting), (boxes, charges) in panels.items():
        legs = 4 if label.endswith("4 legs") else 2
        cfg = next(s for s in evaluation.settings if s.name == setting).config(
            evaluation.base_config
        )
        assert charges == [failure_cost(cfg, legs + 1)]
        by = {b.agent: b for b in boxes}
        # Every circling mission failed and is counted at this group's charge, not another's.
        assert by["circling"].failed == 1.0 and by["circling"].costs == [charges[0]] * 3
        assert by["HJB"].failed == 0.0 and max(by["HJB"].costs) < charges[0]
        mission = "long" if legs == 4 else "long_first2"
        hjb = [r.mission_cost for r in evaluation.episodes
               if (r.agent, r.setting, r.mission) == ("HJB", setting, mission)]  # fmt: skip
        assert sorted(by["HJB"].costs) == sorted(hjb) and by["HJB"].delta is None
        assert by["circling"].delta == pytest.approx(charges[0] - float(np.mean(hjb)))


def test_the_figures_are_written(evaluation: Any, tmp_path: Path) -> None:
    cost_figure(evaluation, tmp_path / "costs.png")
    fig6(evaluation, "long", tmp_path / "fig6_long.png")
    for name in ("costs.png", "fig6_long.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_agent_is_drawn_in_the_colour_of_the_arrows_or_the_circles() -> None:
    agents = ["HJB", "heading-law", "compensating", "PPO-paper", "PPO-extended", "PPO-patch",
              "PPO-patch_strong", "oracle", "a", "b", "c", "d"]  # fmt: skip
    colors = agent_colors(agents)
    assert colors["HJB"] == REFERENCE_COLOR and colors["oracle"] == ORACLE_COLOR
    rgb = {a: np.array(mcolors.to_rgb(c)) for a, c in colors.items()}
    arrows, circles = np.array(mcolors.to_rgb("0.6")), np.array(mcolors.to_rgb("tab:red"))
    for a, c in rgb.items():
        assert np.abs(c - arrows).max() > 0.25, a
        assert np.abs(c - circles).max() > 0.25, a
    # The first ten agents all differ (the default evaluation has eight).
    assert len({colors[a] for a in agents[:10]}) == 10
