"""The catalogue's only uses of names that are not public API: functions whose own
argument checks it tests directly. When a module moves, fix the import here; every
other case goes through ``auv_gym``, ``auv_gym.hjb``, ``baselines.evaluation`` or the
``auv-gym`` command."""

from __future__ import annotations

from typing import Any


def HJBAgent(*args: Any, **kwargs: Any) -> Any:  # noqa: N802  (stands for the class)
    from baselines.hjb_agent import HJBAgent

    return HJBAgent(*args, **kwargs)


def check_resolution(*args: Any, **kwargs: Any) -> Any:
    from auv_gym.hjb.world.chain import check_resolution

    return check_resolution(*args, **kwargs)


def leg_grid(*args: Any, **kwargs: Any) -> Any:
    from auv_gym.hjb.world.chain import leg_grid

    return leg_grid(*args, **kwargs)


def simulate_feedback(*args: Any, **kwargs: Any) -> Any:
    from auv_gym.hjb.relative.simulate import simulate_feedback

    return simulate_feedback(*args, **kwargs)


def mean_halfwidth(*args: Any, **kwargs: Any) -> Any:
    from auv_gym.benchmark.stats import mean_halfwidth

    return mean_halfwidth(*args, **kwargs)


def load_tracks(path: Any) -> Any:
    """What ``auv-gym figures`` reads of a report's ``trajectories.npz``."""
    from baselines.evaluation.report import _load_tracks

    return _load_tracks(path)
