"""The suite's fixed definition and its shipped references, both checksummed package data.

``auv_gym/data/suite/<version>/suite.json`` fixes, per tier, the missions (each with its
current placement and its episode seeds) and the single legs of the leg-efficiency track
(start, target, start heading, placement, seeds). ``references/<tier>.json`` beside it
holds the per-episode mission costs of the blind HJB law and of the oracle on exactly
those episodes. Every file carries ``sha256``: the SHA-256 of its canonical content
(:func:`canonical_sha256`: the JSON without the ``sha256`` key, sorted keys, no spaces,
floats in ``repr``, which round-trips them bit for bit); a references file also carries
the suite's ``sha256`` (``suite_sha256``) and ``suite_version``. Loading verifies all of
them, so an edited cost, seed or placement is refused (``ValueError`` naming the file).
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from auv_gym.benchmark.tiers import TIERS, check_tier
from auv_gym.envs.common import PlacementTuple

#: The suite's version (the folder of its package data).
SUITE_VERSION = "waypoint-v1"
#: Where the suite's package data live.
DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "suite"
#: The two reference agents of every file (blind HJB law, world-frame HJB oracle).
REFERENCE_AGENTS = ("blind", "oracle")
#: The two tracks.
TRACKS = ("mission", "leg")


def canonical_sha256(content: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of ``content`` without its ``sha256`` key, as canonical JSON."""
    body = {k: v for k, v in content.items() if k != "sha256"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def with_sha256(content: Mapping[str, Any]) -> dict[str, Any]:
    """``content`` with its ``sha256`` (:func:`canonical_sha256`) set."""
    return {**content, "sha256": canonical_sha256(content)}


def read_verified(path: Path) -> dict[str, Any]:
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable suite file ({exc})") from exc
    if not isinstance(content, dict) or "sha256" not in content:
        raise ValueError(f"{path}: no sha256 checksum")
    if canonical_sha256(content) != content["sha256"]:
        raise ValueError(f"{path}: checksum mismatch (the file was changed after it was built)")
    return content


@dataclass(frozen=True)
class SuiteMission:
    """One fixed mission of a tier: waypoints, kind, placement (``None``: no current), seeds."""

    name: str
    kind: str
    waypoints: np.ndarray
    placement: PlacementTuple | None
    seeds: tuple[int, ...]


@dataclass(frozen=True)
class SuiteLeg:
    """One fixed single leg of a tier's leg track: start, target, start heading,
    placement (``None``: no current) and seeds."""

    name: str
    start: np.ndarray
    target: np.ndarray
    heading: float
    placement: PlacementTuple | None
    seeds: tuple[int, ...]

    @property
    def waypoints(self) -> np.ndarray:
        return np.stack([self.start, self.target])


@dataclass(frozen=True)
class Suite:
    """The suite's definition (:func:`load_suite`): per tier, missions and legs.

    Missions run under the tier's config (time limit ``time_per_leg`` per leg); legs under
    the tier's config with ``max_time = leg_max_time`` (far above the blind law's worst
    case on every leg, so the leg track measures efficiency, not the failure charge).
    """

    version: str
    sha256: str
    mission_episodes: int
    leg_episodes: int
    leg_max_time: float
    missions: Mapping[str, tuple[SuiteMission, ...]]
    legs: Mapping[str, tuple[SuiteLeg, ...]]
    content: Mapping[str, Any]


def _placement(value: Any) -> PlacementTuple | None:
    if value is None:
        return None
    f, sx, sy, sym = value
    return int(f), float(sx), float(sy), int(sym)


def _frozen(values: Sequence[float]) -> np.ndarray:
    a = np.array(values, dtype=np.float64)
    a.setflags(write=False)
    return a


def suite_from_content(content: Mapping[str, Any]) -> Suite:
    """A :class:`Suite` from a definition's JSON content (not checked against a file)."""
    wps = {m["name"]: (m["kind"], m["waypoints"]) for m in content["missions"]}
    missions, legs = {}, {}
    for tier, spec in content["tiers"].items():
        missions[tier] = tuple(
            SuiteMission(name, wps[name][0], _frozen(wps[name][1]), _placement(m["placement"]),
                         tuple(int(s) for s in m["seeds"]))
            for name, m in spec["missions"].items()
        )  # fmt: skip
        legs[tier] = tuple(
            SuiteLeg(g["name"], _frozen(g["start"]), _frozen(g["target"]), float(g["heading"]),
                     _placement(g["placement"]), tuple(int(s) for s in g["seeds"]))
            for g in spec["legs"]
        )  # fmt: skip
    return Suite(
        str(content["suite_version"]), str(content.get("sha256", "")),
        int(content["mission_episodes"]), int(content["leg_episodes"]),
        float(content["leg_max_time"]),
        MappingProxyType(missions), MappingProxyType(legs), MappingProxyType(dict(content)),
    )  # fmt: skip


def suite_dir(version: str = SUITE_VERSION) -> Path:
    """The package-data folder of suite ``version``."""
    return DATA_DIR / version


@functools.lru_cache(maxsize=4)
def load_suite(version: str = SUITE_VERSION) -> Suite:
    """The shipped suite ``version``, its checksum verified."""
    if version != SUITE_VERSION:
        raise ValueError(f"suite version must be {SUITE_VERSION!r}; got {version!r}")
    path = suite_dir(version) / "suite.json"
    content = read_verified(path)
    if content.get("suite_version") != version:
        raise ValueError(f"{path}: suite_version {content.get('suite_version')!r} != {version!r}")
    if set(content["tiers"]) != set(TIERS):
        raise ValueError(f"{path}: tiers {sorted(content['tiers'])} != {sorted(TIERS)}")
    return suite_from_content(content)


@dataclass(frozen=True)
class References:
    """A tier's shipped per-episode reference costs (:func:`load_references`).

    ``costs[agent][track][name]``: the ``(episodes,)`` mission costs of ``agent``
    (``"blind"`` or ``"oracle"``) on the mission or leg ``name`` of ``track``
    (``"mission"`` or ``"leg"``), episode ``e`` on the suite's seed ``e``.
    """

    tier: str
    suite_version: str
    sha256: str
    suite_sha256: str
    costs: Mapping[str, Mapping[str, Mapping[str, np.ndarray]]]
    content: Mapping[str, Any]

    def of(self, agent: str, track: str, names: Sequence[str], episodes: int) -> list[np.ndarray]:
        """The first ``episodes`` costs of each of ``names``, in that order."""
        table = self.costs[agent][track]
        return [table[n][:episodes] for n in names]


def references_from_content(content: Mapping[str, Any]) -> References:
    """:class:`References` from a references file's JSON content."""
    costs = {
        agent: {t: {n: _frozen(v) for n, v in content[agent][t].items()} for t in TRACKS}
        for agent in REFERENCE_AGENTS
    }
    return References(
        str(content["tier"]), str(content["suite_version"]), str(content.get("sha256", "")),
        str(content["suite_sha256"]), MappingProxyType(costs), MappingProxyType(dict(content)),
    )  # fmt: skip


def references_path(tier: str, version: str = SUITE_VERSION) -> Path:
    """The shipped references file of ``tier``."""
    return suite_dir(version) / "references" / f"{check_tier(tier)}.json"


@functools.lru_cache(maxsize=16)
def load_references(tier: str, version: str = SUITE_VERSION) -> References:
    """``tier``'s shipped per-episode blind-law and oracle costs, verified on load.

    The file's own checksum, its ``suite_version`` and its ``suite_sha256`` (the suite
    definition it was built on) must all match, and it must hold every episode of every
    mission and leg of the tier; otherwise ``ValueError`` naming the file.
    """
    tier = check_tier(tier)
    suite = load_suite(version)
    path = references_path(tier, version)
    refs = references_from_content(read_verified(path))
    if refs.suite_version != version or refs.tier != tier:
        raise ValueError(
            f"{path}: built for {refs.suite_version}/{refs.tier}, not {version}/{tier}"
        )
    if refs.suite_sha256 != suite.sha256:
        raise ValueError(f"{path}: built on another suite definition (suite_sha256 differs)")
    check_complete(refs, suite, tier, path)
    return refs


def check_complete(refs: References, suite: Suite, tier: str, where: Any) -> None:
    """``refs`` holds every episode of every mission and leg of ``suite``'s ``tier``."""
    want = {"mission": ({m.name for m in suite.missions[tier]}, suite.mission_episodes),
            "leg": ({g.name for g in suite.legs[tier]}, suite.leg_episodes)}  # fmt: skip
    for agent in REFERENCE_AGENTS:
        for track, (names, episodes) in want.items():
            got = refs.costs[agent][track]
            if set(got) != names or any(got[n].shape != (episodes,) for n in names):
                raise ValueError(f"{where}: {agent} {track} costs do not cover the suite")
            if not all(np.isfinite(got[n]).all() for n in names):
                raise ValueError(f"{where}: {agent} {track} costs are not all finite")
