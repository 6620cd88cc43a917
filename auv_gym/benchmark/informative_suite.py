"""The informative suite ``informative-v2`` (``AUVInformative-v0``, docs/MODEL.md §6): its
fixed missions and seeds, and the shipped per-episode references, as checksummed package
data beside the waypoint suite (``auv_gym/data/suite/informative-v2/``).

``suite.json`` fixes the missions (a field -- ``"default"`` or index ``j`` of the random
bank of ``random_fields`` fields from ``random_field_seed`` with land chance
``random_land``, a seed other than the training bank's -- with its start and end; a
random field's values carry their SHA-256, so a changed generator is refused) and, per
tier, the time budget, the missions and the episode seeds. ``references/<tier>.json``
holds, per reference agent and mission, the delivered information and the reach flag of
every episode, the episode's certified bound (agent-independent: common noise), the
plans the agents flew and which agent is the strongest (score 1). Loading verifies the
checksums (:func:`~auv_gym.benchmark.suite.canonical_sha256`) as for the waypoint suite.

One rollout, :func:`run_mission`, measures the scored policy and the references alike.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

from auv_gym.benchmark.suite import DATA_DIR, read_verified
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.fields import UncertaintyField
from auv_gym.validation import check_choice

#: The informative suite's version (the folder of its package data).
INFORMATIVE_VERSION = "informative-v2"
#: The informative tiers: the default budget and the two budget tiers.
INFORMATIVE_TIERS: tuple[str, ...] = ("informative", "informative-short", "informative-long")
#: Each informative tier's registered Gymnasium id.
INFORMATIVE_TIER_IDS: MappingProxyType[str, str] = MappingProxyType({
    "informative": "AUVInformative-v0",
    "informative-short": "AUVInformative-Short-v0",
    "informative-long": "AUVInformative-Long-v0",
})  # fmt: skip
#: Every name :func:`check_informative_tier` accepts, for typing:
#: :func:`auv_gym.benchmark.evaluate` on one of these returns an ``InformativeResult``.
InformativeTierName = Literal[
    "informative", "informative-short", "informative-long",
    "AUVInformative-v0", "AUVInformative-Short-v0", "AUVInformative-Long-v0",
]  # fmt: skip
#: The tracks of the informative tiers: missions only (no single-leg track).
INFORMATIVE_TRACKS: tuple[str, ...] = ("mission",)
#: The reference agents: the paper's decoupled method (score 0) and the other baselines.
REFERENCE_AGENTS = ("paper", "adaptive", "budget_aware", "greedy")
#: Agents that may be the strongest (score 1).
STRONGEST_CANDIDATES = ("adaptive", "budget_aware", "greedy")


def check_informative_tier(tier: Any) -> str:
    """``tier`` as one of :data:`INFORMATIVE_TIERS` (its registered id is accepted too)."""
    by_id = {v: k for k, v in INFORMATIVE_TIER_IDS.items()}
    if isinstance(tier, str) and tier in by_id:
        return by_id[tier]
    return check_choice("tier", tier, INFORMATIVE_TIERS)


def tier_physics(tier: str) -> Any:
    """A tier's vehicle physics (an :class:`~auv_gym.config.AUVConfig`), waypoint or
    informative: what a policy is built for (e.g. the HJB law's solve)."""
    if isinstance(tier, str) and (
        tier in INFORMATIVE_TIERS or tier in INFORMATIVE_TIER_IDS.values()
    ):
        return InformativeConfig().physics
    from auv_gym.benchmark.tiers import tier_config

    return tier_config(tier)


@dataclass(frozen=True)
class InformativeMission:
    """A fixed mission: its field (an :class:`UncertaintyField`), start and end."""

    name: str
    field: UncertaintyField
    start: np.ndarray
    end: np.ndarray


@dataclass(frozen=True)
class InformativeTier:
    """A tier of the suite: its config (time budget), missions and episode seeds."""

    name: str
    config: InformativeConfig
    missions: tuple[InformativeMission, ...]
    seeds: tuple[int, ...]


def field_sha256(field: UncertaintyField) -> str:
    """SHA-256 of a field's values and land mask (float64 and bool bytes)."""
    h = hashlib.sha256(np.ascontiguousarray(field.values, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(field.land, dtype=bool).tobytes())
    return h.hexdigest()


def mission_field(spec: Mapping[str, Any], content: Mapping[str, Any]) -> UncertaintyField:
    """The field of a mission record (the default field or one of the random bank)."""
    if spec["field"] == "default":
        return UncertaintyField.default()
    from auv_gym.envs.informative_fields import make_bank

    cfg = InformativeConfig(
        random_fields=int(content["random_fields"]),
        random_field_seed=int(content["random_field_seed"]),
        random_land=float(content["random_land"]),
    )
    return make_bank("random", cfg).fields[int(spec["field_index"])]


def tiers_from_content(
    content: Mapping[str, Any], where: Any = "suite"
) -> dict[str, InformativeTier]:
    """The tiers of a suite definition's JSON content; a random field whose values
    differ from the recorded SHA-256 is a ``ValueError`` naming ``where``."""
    missions = {}
    for spec in content["missions"]:
        field = mission_field(spec, content)
        if "field_sha256" in spec and field_sha256(field) != spec["field_sha256"]:
            raise ValueError(f"{where}: mission {spec['name']}'s field differs from the suite's")
        s, e = (np.array(spec[k], dtype=np.float64) for k in ("start", "end"))
        missions[spec["name"]] = InformativeMission(spec["name"], field, s, e)
    out = {}
    for name, t in content["tiers"].items():
        cfg = InformativeConfig(time_budget=float(t["time_budget"]))
        ms = tuple(missions[m] for m in t["missions"])
        out[name] = InformativeTier(name, cfg, ms, tuple(int(s) for s in t["seeds"]))
    return out


def informative_dir() -> Path:
    """The package-data folder of the informative suite."""
    return DATA_DIR / INFORMATIVE_VERSION


@functools.lru_cache(maxsize=2)
def load_informative_suite() -> tuple[dict[str, InformativeTier], str]:
    """The shipped tiers and the suite file's SHA-256, verified."""
    path = informative_dir() / "suite.json"
    content = read_verified(path)
    if content.get("suite_version") != INFORMATIVE_VERSION:
        raise ValueError(
            f"{path}: suite_version {content.get('suite_version')!r} is not "
            f"{INFORMATIVE_VERSION!r}, the one informative suite this auv_gym reads"
        )
    if set(content["tiers"]) != set(INFORMATIVE_TIERS):
        raise ValueError(f"{path}: tiers {sorted(content['tiers'])} != {list(INFORMATIVE_TIERS)}")
    return tiers_from_content(content, path), str(content["sha256"])


@dataclass(frozen=True)
class InformativeReferences:
    """A tier's shipped references: ``delivered[agent][mission]`` and
    ``reached[agent][mission]`` ``(episodes,)`` arrays, ``bound[mission]``, ``strongest``."""

    tier: str
    sha256: str
    delivered: Mapping[str, Mapping[str, np.ndarray]]
    reached: Mapping[str, Mapping[str, np.ndarray]]
    bound: Mapping[str, np.ndarray]
    strongest: str
    content: Mapping[str, Any]


def references_from_content(content: Mapping[str, Any]) -> InformativeReferences:
    """:class:`InformativeReferences` from a references file's JSON content."""

    def arrays(table: Mapping[str, Any], dtype: Any) -> dict[str, np.ndarray]:
        return {m: np.array(v, dtype=dtype) for m, v in table.items()}

    agents = content["agents"]
    return InformativeReferences(
        str(content["tier"]), str(content.get("sha256", "")),
        {a: arrays(agents[a]["delivered"], np.float64) for a in REFERENCE_AGENTS},
        {a: arrays(agents[a]["reached"], bool) for a in REFERENCE_AGENTS},
        arrays(content["bound"], np.float64), str(content["strongest"]), dict(content),
    )  # fmt: skip


def strongest_agent(delivered: Mapping[str, Mapping[str, np.ndarray]]) -> str:
    """The candidate with the largest mean over missions of its mission means."""
    means = {a: float(np.mean([v.mean() for v in delivered[a].values()]))
             for a in STRONGEST_CANDIDATES}  # fmt: skip
    return max(STRONGEST_CANDIDATES, key=lambda a: means[a])


@functools.lru_cache(maxsize=8)
def load_informative_references(tier: str) -> InformativeReferences:
    """``tier``'s shipped references, verified: the checksum, the suite they were built on
    and that they cover every episode of every mission (``ValueError`` naming the file)."""
    tier = check_informative_tier(tier)
    tiers, suite_sha = load_informative_suite()
    path = informative_dir() / "references" / f"{tier}.json"
    content = read_verified(path)
    if content.get("tier") != tier or content.get("suite_sha256") != suite_sha:
        raise ValueError(f"{path}: built for another tier or suite definition")
    refs = references_from_content(content)
    t = tiers[tier]
    want = {m.name for m in t.missions}
    k = len(t.seeds)
    for table in (*refs.delivered.values(), *refs.reached.values(), refs.bound):
        if set(table) != want or any(v.shape != (k,) for v in table.values()):
            raise ValueError(f"{path}: the references do not cover the suite's episodes")
    return refs


#: ``act(env, obs) -> (n, 1)`` actions: how the rollout queries an agent.
Act = Callable[[Any, Any], Any]


def run_mission(
    act: Act,
    config: InformativeConfig,
    mission: InformativeMission,
    seeds: Sequence[int],
    *,
    bounds: bool = False,
    record_path: bool = False,
) -> dict[str, Any]:
    """One episode per seed of ``mission`` (one native vector env of ``len(seeds)``).

    Returns per-episode arrays ``delivered``, ``information``, ``reached``, ``reason``,
    ``measurements``, ``time`` and, with ``bounds``, ``bound`` (the certified bound of
    each episode); with ``record_path``, the first episode's ``path`` and ``sites``.
    Sub-environments that finished get actions but are not counted (NEXT_STEP autoreset).
    """
    from auv_gym.envs.informative_vector import AUVInformativeVectorEnv

    n = len(seeds)
    env = AUVInformativeVectorEnv(
        n, config=config, field=mission.field, start=mission.start, end=mission.end
    )
    obs, _ = env.reset(seed=[int(s) for s in seeds])
    rec: dict[str, Any] = {
        k: np.zeros(n) for k in ("delivered", "information", "measurements", "time")
    }
    if bounds:
        rec["bound"] = np.array([env.upper_bound(i) for i in range(n)])
    rec["reason"] = np.empty(n, dtype=object)
    done = np.zeros(n, dtype=bool)
    path = [(float(env.core.x[0]), float(env.core.y[0]))]
    while not done.all():
        obs, _, term, _, info = env.step(act(env, obs))
        if record_path and not done[0]:
            path.append((float(info["x"][0]), float(info["y"][0])))
        new = term & ~done
        if record_path and new[0]:
            rec["sites"] = env.core.sites[0, : env.core.count[0]].copy()
        for k in ("delivered", "information", "measurements", "time"):
            rec[k][new] = info[k][new]
        rec["reason"][new] = info["reason"][new]
        done |= term
    rec["reached"] = rec["reason"] == "reached"
    if record_path:
        rec["path"] = np.array(path)
    return rec
