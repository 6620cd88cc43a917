"""Benchmark agents on the same missions, current fields and noise (common random numbers).

- :mod:`~baselines.evaluation.agents` -- :class:`Agent`, :class:`Setting`, the Fig. 6 settings.
- :mod:`~baselines.evaluation.missions` -- mission sources, each with an explicit kind.
- :mod:`~baselines.evaluation.harness` -- :func:`evaluate` and :func:`run_batch`: rollouts on
  the native vector env, per-episode seeds from the mission names.
- :mod:`~baselines.evaluation.stats` -- typed aggregates with Student t / Welch / Wilson
  intervals and paired differences (:func:`summarize`).
- :mod:`~baselines.evaluation.report` -- ``table.md``, ``episodes.csv``, ``summary.json``,
  ``trajectories.npz`` (:func:`write_report`, :func:`load_evaluation`).
- :mod:`~baselines.evaluation.figures` -- Fig. 6 and the cost distributions.

Per-episode metrics (:class:`EpisodeRecord`): mission time, cost = -return = the paper's
eq. 9 summed over the legs (``cost_time`` + ``cost_control``) plus ``cost_boundary``
(eq. 23's penalty when lost), waypoints reached, lost, truncated, and the time of each leg.
"""

from baselines.evaluation.agents import (
    FIG6_SETTINGS,
    REFERENCE_AGENT,
    Agent,
    Predictor,
    Setting,
)
from baselines.evaluation.figures import cost_figure, fig6
from baselines.evaluation.harness import (
    TRAJECTORY_STRIDE,
    BatchRun,
    episode_seeds,
    evaluate,
    mission_key,
    run_batch,
)
from baselines.evaluation.missions import (
    MANIFEST,
    MISSIONS_DIR,
    RANDOM,
    SA_PLANNED,
    MissionSource,
    mission_groups,
    random_missions,
    shipped_missions,
)
from baselines.evaluation.records import BatchMetrics, EpisodeRecord, Evaluation
from baselines.evaluation.report import (
    episodes_csv,
    load_evaluation,
    markdown_table,
    save_trajectories,
    write_report,
)
from baselines.evaluation.stats import (
    CONFIDENCE,
    GroupStats,
    Interval,
    PairedStats,
    Rate,
    RelativeInterval,
    Summary,
    mean_ci,
    stratified_mean_ci,
    summarize,
    wilson_ci,
)

__all__ = [
    "CONFIDENCE",
    "FIG6_SETTINGS",
    "MANIFEST",
    "MISSIONS_DIR",
    "RANDOM",
    "REFERENCE_AGENT",
    "SA_PLANNED",
    "TRAJECTORY_STRIDE",
    "Agent",
    "BatchMetrics",
    "BatchRun",
    "EpisodeRecord",
    "Evaluation",
    "GroupStats",
    "Interval",
    "MissionSource",
    "PairedStats",
    "Predictor",
    "Rate",
    "RelativeInterval",
    "Setting",
    "Summary",
    "cost_figure",
    "episode_seeds",
    "episodes_csv",
    "evaluate",
    "fig6",
    "load_evaluation",
    "markdown_table",
    "mean_ci",
    "mission_groups",
    "mission_key",
    "random_missions",
    "run_batch",
    "save_trajectories",
    "shipped_missions",
    "stratified_mean_ci",
    "summarize",
    "wilson_ci",
    "write_report",
]
