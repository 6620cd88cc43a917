"""Benchmark agents on the same missions, current fields and noise (common random numbers).

- :mod:`~baselines.evaluation.agents` -- :class:`Agent`, :class:`Setting`, the Fig. 6 settings.
- :mod:`~baselines.evaluation.missions` -- mission sources, each with an explicit kind.
- :mod:`~baselines.evaluation.harness` -- :func:`evaluate`: rollouts on the native vector env
  (:func:`run_batch`, shared with the suite: :mod:`auv_gym.benchmark.rollout`), per-episode
  seeds from the mission names; the mission cost and the interval arithmetic are
  :mod:`auv_gym.benchmark.costs` and :mod:`auv_gym.benchmark.stats`.
- :mod:`~baselines.evaluation.stats` -- typed aggregates with Student t / Welch / Wilson
  intervals and paired differences.
- :mod:`~baselines.evaluation.score` -- the normalised score (0 = blind HJB, 1 = oracle).
- :mod:`~baselines.evaluation.summary` -- :func:`summarize`: everything a report states.
- :mod:`~baselines.evaluation.report` -- ``table.md``, ``episodes.csv``, ``summary.json``,
  ``trajectories.npz`` (:func:`write_report`, :func:`load_evaluation`).
- :mod:`~baselines.evaluation.figures` -- Fig. 6 and the cost distributions.

Per-episode metrics (:class:`EpisodeRecord`): mission time, cost = -return = the paper's
eq. 9 summed over the legs (``cost_time`` + ``cost_control``) plus ``cost_boundary``
(eq. 23's penalty when lost), waypoints reached, lost, truncated, and the time of each leg.
"""

from auv_gym.benchmark.rollout import (
    FIXED_PLACEMENT_OPTION,
    TRAJECTORY_STRIDE,
    BatchMetrics,
    BatchRun,
    run_batch,
)
from baselines.evaluation.agents import (
    BENCHMARK_SETTINGS,
    FIG6_SETTINGS,
    ORACLE_AGENT,
    REFERENCE_AGENT,
    STRONG_CURRENTS,
    Agent,
    Predictor,
    Setting,
)
from baselines.evaluation.figures import cost_figure, fig6
from baselines.evaluation.harness import episode0_placements, evaluate
from baselines.evaluation.missions import (
    MANIFEST,
    MISSIONS_DIR,
    RANDOM,
    SA_PLANNED,
    MissionSource,
    leading_legs,
    oracle_plan,
    random_missions,
    shipped_missions,
)
from baselines.evaluation.records import EpisodeRecord, Evaluation, RunKey, TrackKey
from baselines.evaluation.report import (
    episodes_csv,
    load_evaluation,
    markdown_table,
    save_trajectories,
    scores_csv,
    write_report,
)
from baselines.evaluation.score import NormalisedScore, normalised_scores, ratio_ci
from baselines.evaluation.seeds import episode_seeds, mission_key
from baselines.evaluation.stats import (
    CONFIDENCE,
    GroupStats,
    Interval,
    PairedStats,
    Rate,
    RelativeInterval,
    mean_ci,
    mission_groups,
    stratified_mean_ci,
    wilson_ci,
)
from baselines.evaluation.summary import Summary, summarize

__all__ = [
    "BENCHMARK_SETTINGS",
    "CONFIDENCE",
    "FIG6_SETTINGS",
    "FIXED_PLACEMENT_OPTION",
    "MANIFEST",
    "MISSIONS_DIR",
    "ORACLE_AGENT",
    "RANDOM",
    "REFERENCE_AGENT",
    "SA_PLANNED",
    "STRONG_CURRENTS",
    "TRAJECTORY_STRIDE",
    "TrackKey",
    "Agent",
    "BatchMetrics",
    "BatchRun",
    "EpisodeRecord",
    "Evaluation",
    "GroupStats",
    "Interval",
    "MissionSource",
    "NormalisedScore",
    "PairedStats",
    "Predictor",
    "Rate",
    "RelativeInterval",
    "RunKey",
    "Setting",
    "Summary",
    "cost_figure",
    "episode0_placements",
    "episode_seeds",
    "episodes_csv",
    "evaluate",
    "fig6",
    "leading_legs",
    "load_evaluation",
    "markdown_table",
    "mean_ci",
    "mission_groups",
    "mission_key",
    "normalised_scores",
    "oracle_plan",
    "ratio_ci",
    "random_missions",
    "run_batch",
    "save_trajectories",
    "scores_csv",
    "shipped_missions",
    "stratified_mean_ci",
    "summarize",
    "wilson_ci",
    "write_report",
]
