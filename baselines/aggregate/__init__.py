"""Aggregate statistics over seeds x missions with rliable (``pip install 'auv_gym[stats]'``).

- :mod:`~baselines.aggregate.table` -- the per-(setting, agent, seed, mission) table of
  normalised scores, read from evaluation reports or a CSV.
- :mod:`~baselines.aggregate.compute` -- :func:`aggregate`: IQM (and median, mean,
  optimality gap) with stratified bootstrap intervals, performance profiles and the
  probability of improvement over the blind HJB, all by rliable, seeded.
- :mod:`~baselines.aggregate.report` -- :func:`write_aggregate`: Markdown, CSV, JSON, PNG.
- :mod:`~baselines.aggregate.multiseed` -- per-seed evaluations of trained models as
  sweep tasks, read back into one table.
- :mod:`~baselines.aggregate.curves` -- learning curves over seeds (evaluation return
  against env steps and wall time), grouped by (algorithm, preset);
  ``scripts/figure_learning.py`` draws them.

rliable is imported on first use, so importing this package needs only the core install.
``auv-gym aggregate`` (:mod:`baselines.cli.aggregate`) is its command line.
"""

from baselines.aggregate.compute import (
    METRICS,
    POI,
    Aggregate,
    Estimate,
    SettingAggregate,
    aggregate,
    aggregate_setting,
    interval_estimates,
    pairwise_improvement,
    performance_profiles,
    probability_of_improvement,
)
from baselines.aggregate.multiseed import (
    discover_runs,
    evaluate_seed,
    evaluate_seeds,
    model_agent,
    run_multiseed,
    seed_table,
    seed_tasks,
)
from baselines.aggregate.report import markdown, write_aggregate
from baselines.aggregate.table import (
    TABLE_COLUMNS,
    ScoreTable,
    merge,
    read_report,
    read_sources,
    read_table_csv,
    split_agent,
)

__all__ = [
    "METRICS",
    "POI",
    "TABLE_COLUMNS",
    "Aggregate",
    "Estimate",
    "ScoreTable",
    "SettingAggregate",
    "aggregate",
    "aggregate_setting",
    "discover_runs",
    "evaluate_seed",
    "evaluate_seeds",
    "interval_estimates",
    "markdown",
    "merge",
    "model_agent",
    "pairwise_improvement",
    "performance_profiles",
    "probability_of_improvement",
    "read_report",
    "read_sources",
    "read_table_csv",
    "run_multiseed",
    "seed_table",
    "seed_tasks",
    "split_agent",
    "write_aggregate",
]
