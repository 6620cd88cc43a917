"""The evaluation harness, kept importable from its earlier path.

Everything lives in :mod:`baselines.evaluation` (harness, statistics, reports, figures,
mission sources); this module re-exports its public names.
"""

from baselines.evaluation import *  # noqa: F403
from baselines.evaluation import __all__ as __all__
from baselines.evaluation.agents import as_agent as _as_agent  # noqa: F401
from baselines.evaluation.report import jsonable as _jsonable  # noqa: F401
