"""Rollouts of the ``AUVInformative-v0`` baselines on fixed missions, on common noise
(episode ``j`` of every agent is seeded ``seed + j``), with the per-episode bound."""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.benchmark.informative_suite import InformativeMission, run_mission
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_fields import draw_endpoints, make_bank
from auv_gym.fields import UncertaintyField
from auv_gym.planning import default_endpoints
from baselines.informative.agents import WaypointTracker
from baselines.informative.guard import GUARD
from baselines.informative.paths import FloatArray, LegModel, information_along, sample_polyline
from baselines.informative.planner import plan_budgeted

#: A fixed mission: a field and its start and end (the suite's record).
Mission = InformativeMission


#: The bank the suite's random missions come from (``InformativeConfig`` fields, stated in
#: suite.json): another ``random_field_seed`` than the training bank's (0), with land.
SUITE_BANK: dict[str, Any] = {"random_fields": 8, "random_field_seed": 2027, "random_land": 0.5}


def suite_field_indices(config: InformativeConfig, n_random: int) -> list[int]:
    """The suite bank's fields of the random missions: land-free and with land in turn
    (``random-0`` on the first land-free field, ``random-1`` on the first with land, ...)."""
    bank = make_bank("random", config.replace(**SUITE_BANK))
    kinds = ([i for i, f in enumerate(bank.fields) if not f.land.any()],
             [i for i, f in enumerate(bank.fields) if f.land.any()])  # fmt: skip
    order = [k[j] for j in range(bank.size) for k in kinds if j < len(k)]
    return order[:n_random]


def suite_missions(config: InformativeConfig, n_random: int = 2, seed: int = 2012) -> list[Mission]:
    """The default coastal mission and ``n_random`` missions on the fields
    :func:`suite_field_indices` of the suite bank :data:`SUITE_BANK` (disjoint from the
    training bank), endpoints drawn from ``seed``."""
    f = UncertaintyField.default()
    s, e = default_endpoints(f)
    out = [Mission("default", f, s, e)]
    cfg = config.replace(**SUITE_BANK)
    bank = make_bank("random", cfg)
    rng = np.random.default_rng(seed)
    for j, index in enumerate(suite_field_indices(config, n_random)):
        _, s, e = draw_endpoints(rng, bank, cfg, index=index)
        out.append(Mission(f"random-{j}", bank.fields[index], s, e))
    return out


def straight_reference(mission: Mission, config: InformativeConfig) -> float:
    """The information of the straight segment start -> end under the env's rule, sampled
    at the vehicle's step ``v dt`` (deterministic; land on the way is ignored)."""
    pts = np.stack([mission.start, mission.end])
    spacing = config.physics.v * config.physics.dt
    return information_along(mission.field, sample_polyline(pts, spacing), config.d_r)[0]


def rollout(
    mission: Mission, config: InformativeConfig, agent: Any, seeds: list[int]
) -> dict[str, Any]:
    """Run ``agent`` for one episode per seed (one vector env of ``len(seeds)``); returns
    per-episode arrays ``delivered``, ``information``, ``reached``, ``reason``,
    ``measurements``, ``bound``, ``time`` and the first episode's ``path`` and ``sites``
    (the suite's rollout, :func:`auv_gym.benchmark.informative_suite.run_mission`)."""
    return run_mission(agent.act, config, mission, seeds, bounds=True, record_path=True)


#: Seeds of the calibration rollouts: disjoint from the evaluation seeds (0, 1, ...).
CALIBRATION_SEED = 10_000


def calibrated_plan(
    mission: Mission,
    config: InformativeConfig,
    model: LegModel,
    *,
    rounds: int = 4,
    episodes: int = 16,
    iterations: int = 2000,
    reserve: float = 3.0,
) -> tuple[FloatArray, list[dict[str, float]]]:
    """The budget-aware plan with an empirical margin: plan for an effective budget, fly
    it ``episodes`` times on calibration seeds (:data:`CALIBRATION_SEED` ..., never the
    evaluation's), and shrink the effective budget by ``(T - reserve) / slowest`` until
    every calibration flight reaches the end ``reserve`` before the budget (at most
    ``rounds`` plans; the last is returned). Returns the plan and one record per round."""
    budget, log = config.time_budget, []
    seeds = [CALIBRATION_SEED + j for j in range(episodes)]
    plan = None
    for r in range(rounds):
        plan = plan_budgeted(
            mission.field, mission.start, mission.end, config, model,
            seed=r, iterations=iterations, budget=budget,
        )  # fmt: skip
        tracker = plan_tracker(model, plan, episodes, config)
        rec = rollout(mission, config, tracker, seeds)
        slowest = float(np.max(np.where(rec["reached"], rec["time"], 1.1 * config.time_budget)))
        log.append({"budget": budget, "slowest": slowest, "reach": float(rec["reached"].mean())})
        if rec["reached"].all() and slowest <= config.time_budget - reserve:
            break
        budget *= (config.time_budget - reserve) / slowest
    assert plan is not None
    return plan, log


def plan_tracker(
    model: LegModel, plan: FloatArray, n: int, config: InformativeConfig
) -> WaypointTracker:
    """``plan`` tracked by HJB in ``n`` sub-environments with the late-skip guard of every
    baseline tracker (:data:`~baselines.informative.guard.GUARD`): the paper's and the
    adaptive decoupled method and the budget-aware planner alike."""
    return WaypointTracker(model, [plan] * n, config.physics.delta, guard=GUARD)
