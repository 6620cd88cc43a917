"""Mission sources, each mission with an explicit kind.

:func:`shipped_missions` reads the SA-planned missions shipped under
``baselines/missions/`` and :func:`random_missions` draws random feasible ones; both
return :class:`MissionSource` values, which carry their kind (:data:`SA_PLANNED`,
:data:`RANDOM`, or ``"<method>-planned"`` for a shipped mission planned another way).
The report groups missions by that kind
(:func:`baselines.evaluation.stats.mission_groups`), never by their names.
A plain ``(n, 2)`` array or :class:`auv_gym.planning.Mission` given to the harness has no
kind (:data:`UNSPECIFIED`) and belongs to no group.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.fields import UncertaintyField
from auv_gym.planning import Mission, default_endpoints, random_feasible_mission
from auv_gym.validation import check_int

#: Where the shipped SA-planned missions live (``*.json``, :class:`auv_gym.planning.Mission`).
MISSIONS_DIR = Path(__file__).resolve().parent.parent / "missions"
#: The file beside the missions that records how they were made (not a mission).
MANIFEST = "manifest.json"

#: Kinds of missions.
SA_PLANNED = "SA-planned"
RANDOM = "random"
UNSPECIFIED = ""
#: Planning methods whose missions are SA-planned (:data:`auv_gym.planning.METHODS`).
SA_METHODS = ("paper", "adaptive")


@dataclass(frozen=True, eq=False)
class MissionSource:
    """A mission's ``(n, 2)`` waypoints, its kind, and the planner's record if any.

    Has ``.waypoints``, so the environments accept it wherever a mission goes.
    """

    waypoints: np.ndarray
    kind: str
    record: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str):
            raise TypeError(f"kind must be a str; got {type(self.kind).__name__}")
        wp = np.array(self.waypoints, dtype=np.float64)
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)


def mission_kind(mission: Any) -> str:
    """The kind of a mission as given to the harness (:data:`UNSPECIFIED` if it has none)."""
    return mission.kind if isinstance(mission, MissionSource) else UNSPECIFIED


def shipped_missions(folder: str | Path | None = None) -> dict[str, MissionSource]:
    """The missions shipped as JSON in ``folder`` (default :data:`MISSIONS_DIR`), by file stem.

    Each one's kind follows its recorded planning method: :data:`SA_PLANNED` for
    :data:`SA_METHODS`, else ``"<method>-planned"``. A missing folder, or one without a
    mission file, is a ``ValueError`` naming the folder.
    """
    root = Path(folder) if folder is not None else MISSIONS_DIR
    if not root.is_dir():
        raise ValueError(f"missions folder {str(root)!r} does not exist or is not a folder")
    files = [p for p in sorted(root.glob("*.json")) if p.name != MANIFEST]
    if not files:
        raise ValueError(f"missions folder {str(root)!r} holds no mission (*.json) file")
    out = {}
    for p in files:
        m = Mission.from_json(p)
        kind = SA_PLANNED if m.method in SA_METHODS else f"{m.method}-planned"
        out[p.stem] = MissionSource(m.waypoints, kind, m)
    return out


def random_missions(
    count: int, seed: int, n: int = 15, v_r: float = 2.0
) -> dict[str, MissionSource]:
    """``count`` random feasible missions (kind :data:`RANDOM`) between the default field's
    coastal endpoints (:func:`auv_gym.planning.random_feasible_mission`, inside the field's
    bounds), named ``random_<k>``."""
    count = check_int("count", count, 0)
    field_ = UncertaintyField.default()
    start, end = default_endpoints(field_)
    rng = np.random.default_rng(seed)
    return {
        f"random_{k}": MissionSource(
            random_feasible_mission(start, end, n, v_r, rng, bounds=field_.bounds), RANDOM
        )
        for k in range(count)
    }


#: A cut mission's kind (:func:`leading_legs`): ``"<kind> (first <k> legs)"`` or ``"first <k> legs"``.
_CUT_KIND = re.compile(r"(^|\s\()first \d+ legs\)?$")


def is_cut_kind(kind: str) -> bool:
    """Whether ``kind`` is that of a mission cut by :func:`leading_legs`."""
    return bool(_CUT_KIND.search(kind))


def leading_legs(missions: Mapping[str, Any], legs: int) -> dict[str, Any]:
    """Each mission cut to its first ``legs`` legs, as a new mission ``<name>_first<legs>``.

    A mission with at most ``legs`` legs is kept whole under its own name. A cut mission's
    kind is ``"<kind> (first <legs> legs)"`` (``"first <legs> legs"`` without a kind).
    """
    legs = check_int("legs", legs, 1)
    out: dict[str, Any] = {}
    for name, m in missions.items():
        wp = np.asarray(getattr(m, "waypoints", m), dtype=np.float64)
        if len(wp) - 1 <= legs:
            out[name] = m
            continue
        kind = mission_kind(m)
        cut = f"{kind} (first {legs} legs)" if kind else f"first {legs} legs"
        out[f"{name}_first{legs}"] = MissionSource(wp[: legs + 1], cut)
    return out


def oracle_plan(
    missions: Mapping[str, Any],
    oracle: str,
    *,
    full: bool = False,
    legs: int = 2,
    max_missions: int | None = None,
) -> tuple[dict[str, Any], dict[str, list[str]]]:
    """The missions of a benchmark run with an oracle, and the oracle's share of them.

    Returns ``(missions, agent_missions)`` for :func:`baselines.evaluation.evaluate`. With
    ``full`` the oracle runs every mission (``agent_missions`` is empty). Otherwise the
    first ``max_missions`` missions (all by default) cut to their first ``legs`` legs
    (:func:`leading_legs`) are added for every agent, and the oracle runs only those, so
    that its solves stay few while its scores stay paired with every other agent's.
    """
    if full:
        return dict(missions), {}
    if max_missions is not None:
        max_missions = check_int("max_missions", max_missions, 1)
    chosen = dict(list(missions.items())[:max_missions])
    cut = leading_legs(chosen, legs)
    return {**missions, **cut}, {oracle: list(cut)}
