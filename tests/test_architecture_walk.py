"""The walk of one mission through ``auv-gym evaluate --full``: which modules it visits.

One small mission is evaluated in-process through the CLI under :func:`sys.setprofile`.
A *stop* is a call into a project module (``auv_gym.*``, ``baselines.*``) from another
project module (the caller: the nearest project frame below it) that carries the mission
-- an argument is its waypoints (the array or an equal copy), its name, or holds one of
them within three levels of containers and object attributes (a dict of missions, an
``Evaluation``, the env's reset options) -- or a return to another module whose value
carries it (where the mission is made). Each call edge (caller function, callee function)
counts at its first traversal with the mission only, so loops over steps, episodes and
scopes add no stops; the return of a call that was a stop is none; module bodies
(imports) are none; consecutive stops in one module are one. The walk is the sequence of
stops; the test asserts that it visits every module at most twice.
``python tests/test_architecture_walk.py`` prints it (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path
from types import CodeType, FrameType, ModuleType
from typing import Any

import numpy as np

from baselines.cli import main

PROJECT = ("auv_gym.", "baselines.")
#: Levels of containers and attributes searched for the mission in a call's arguments.
DEPTH = 3
#: Containers longer than this are not searched (the episode records, the env's arrays).
MAX_ITEMS = 64


def _module(frame: FrameType) -> str:
    return str(frame.f_globals.get("__name__", ""))


def _project(name: str) -> bool:
    return name.startswith(PROJECT) or name in ("auv_gym", "baselines")


class _Mission:
    """Whether a value carries the mission: its waypoints (or an equal array) or its name."""

    def __init__(self, name: str, waypoints: np.ndarray) -> None:
        self.name, self.waypoints = name, waypoints

    def held(self, value: Any, depth: int = DEPTH) -> bool:
        if isinstance(value, str):
            return value == self.name
        if isinstance(value, np.ndarray):
            wp = self.waypoints
            return (
                value.shape == wp.shape
                and value.dtype.kind == "f"
                and bool(np.array_equal(value, wp))
            )
        # A module is code, not data (and reading some of torch's deprecated module
        # attributes warns).
        if depth == 0 or isinstance(value, (int, float, bool, bytes, type, ModuleType)):
            return False
        if value is None:
            return False
        if isinstance(value, dict):
            items = list(value.keys()) + list(value.values()) if len(value) <= MAX_ITEMS else []
        elif isinstance(value, (list, tuple, set, frozenset)):
            items = list(value) if len(value) <= MAX_ITEMS else []
        else:
            attrs = getattr(value, "__dict__", None)
            items = list(attrs.values()) if isinstance(attrs, dict) else []
        return any(self.held(v, depth - 1) for v in items)


def mission_walk(argv: list[str], name: str, waypoints: np.ndarray) -> list[tuple[str, str]]:
    """``[(module, function)]``: the stops of the mission ``name`` while ``main(argv)`` runs."""
    mission = _Mission(name, np.asarray(waypoints, dtype=np.float64))
    seen: set[tuple[str, CodeType, CodeType]] = set()
    stops: list[tuple[str, str]] = []
    entered: set[tuple[CodeType, CodeType]] = set()  # call edges that were stops

    def profile(frame: FrameType, event: str, arg: Any) -> None:
        if event not in ("call", "return") or frame.f_code.co_name == "<module>":
            return
        module = _module(frame)
        if not _project(module):
            return
        caller = frame.f_back
        while caller is not None and not _project(_module(caller)):
            caller = caller.f_back
        if caller is None or _module(caller) == module:
            return
        pair = (caller.f_code, frame.f_code)
        edge = (event, *pair)
        if edge in seen or (event == "return" and pair in entered):
            return  # a loop's later turns, or the return of a call that was a stop
        # A call's locals are its arguments; a return carries its value.
        values = list(frame.f_locals.values()) if event == "call" else [arg]
        if not any(mission.held(v) for v in values):
            return
        seen.add(edge)
        if event == "call":
            entered.add(pair)
        if not stops or stops[-1][0] != module:
            stops.append((module, frame.f_code.co_name))

    sys.setprofile(profile)
    try:
        main(argv)
    finally:
        sys.setprofile(None)
    return stops


def _small_run(out: Path) -> tuple[list[str], str, np.ndarray]:
    """One random 15-waypoint mission, two agents, one setting with currents, 2 episodes."""
    from baselines.evaluation import random_missions

    name, source = next(iter(random_missions(1, 0).items()))
    argv = ["evaluate", "--full", "--agents", "heading-law,compensating", "--max-sa", "0",
            "--random", "1", "--mission-seed", "0", "--settings", "b", "--episodes", "2",
            "--quiet", "--out", str(out)]  # fmt: skip
    return argv, name, source.waypoints


def visits(stops: list[tuple[str, str]]) -> Counter[str]:
    """How many times the walk visits each module."""
    return Counter(m for m, _ in stops)


def test_a_mission_visits_each_module_at_most_twice(tmp_path: Path) -> None:
    argv, name, waypoints = _small_run(tmp_path / "report")
    stops = mission_walk(argv, name, waypoints)
    modules = visits(stops)
    # The walk reaches the dynamics and the report: the measurement sees the whole path.
    assert {"baselines.evaluation.harness", "auv_gym.benchmark.rollout",
            "baselines.evaluation.report"} <= set(modules), stops  # fmt: skip
    walk = " -> ".join(m for m, _ in stops)
    assert max(modules.values()) <= 2, f"{modules.most_common(5)}; walk: {walk}"


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        argv, name, waypoints = _small_run(Path(tmp) / "report")
        stops = mission_walk(argv, name, waypoints)
    for module, function in stops:
        print(f"{module:40s} {function}")
    counts = visits(stops)
    returns = sum(n - 1 for n in counts.values())
    print(f"{len(stops)} stops in {len(counts)} modules, {returns} returns to a module left")
    print(", ".join(f"{m} {n}x" for m, n in counts.most_common() if n > 1))
