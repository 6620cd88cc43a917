"""Build the benchmark suite ``waypoint-v1``: its definition once, its references on demand.

:func:`define_suite` fixed the suite's missions, legs, current placements and seeds
(``auv_gym/data/suite/waypoint-v1/suite.json``, written once by ``python -m baselines.suite
define``); :func:`rebuild_references` recomputes a tier's per-episode costs of the blind
HJB law (bit for bit: a deterministic table policy on fixed seeds) and of the world-frame
HJB oracle (:class:`baselines.oracle.HJBOracleAgent`, to its solver's tolerance) and
:func:`write_references` ships them (``python -m baselines.suite rebuild``; the CLI's
``auv-gym suite rebuild``). :func:`reduced_suite` cuts the suite to a few missions, legs
and episodes, so a test can rebuild part of it and compare with the shipped references.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark import SUITE_VERSION, TIERS, check_tier, load_references, tier_config
from auv_gym.benchmark.runs import ItemRun, run_items, track_config, track_items
from auv_gym.benchmark.suite import (
    References,
    Suite,
    check_complete,
    load_suite,
    references_from_content,
    references_path,
    suite_dir,
    suite_from_content,
    with_sha256,
)
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.fields import UncertaintyField
from auv_gym.hjb import HJBConfig
from auv_gym.io import write_json_atomic
from baselines.evaluation.missions import leading_legs, random_missions, shipped_missions
from baselines.evaluation.seeds import episode_seeds
from baselines.hjb_agent import HJBAgent

#: The seed of the suite's episode seeds, random missions and legs (issue 17).
SUITE_SEED = 17
#: Episodes per mission and per leg.
MISSION_EPISODES = 32
LEG_EPISODES = 32
#: Legs of each shipped SA-planned mission the suite keeps (its first ones).
SA_LEGS = 4
#: Random missions, and their waypoints (start included).
N_RANDOM = 3
RANDOM_WAYPOINTS = 5
#: Single legs per tier, their length (map units), their time limit (``max_time``), and
#: the blind law's time margin: a leg is kept only if the blind law reaches its target in
#: every tier and every episode within ``1 / LEG_TIME_FACTOR`` of the time limit.
N_LEGS = 8
LEG_MAX_TIME = 240.0
LEG_LENGTH = 1.0
LEG_TIME_FACTOR = 4.0
LEG_CANDIDATES = 64
#: The oracle's resolution per tier (beside its defaults). At ``sigma`` = 0.25 a leg's
#: solve at the default h = 0.05 takes minutes on a loaded 2-core machine; h = 0.1 is
#: about 8x cheaper, and there the oracle ties with the blind law at any resolution
#: (README: within 0.2-0.7 % at h = 0.05 and 0.025), so the tier's score is floored anyway.
ORACLE_OPTIONS: dict[str, dict[str, Any]] = {"noisy": {"h": 0.1}}


def blind_agent(tier: str) -> Any:
    """The blind HJB law of ``tier`` (solved for its physics; the solve is scipy only)."""
    return HJBAgent.from_config(HJBConfig.from_env_config(tier_config(tier)))


def oracle_agent(**options: Any) -> Any:
    """The world-frame HJB oracle at its default resolution (``options`` to the agent)."""
    from baselines.oracle import HJBOracleAgent  # needs numba (the oracle extra)

    return HJBOracleAgent(**options)


def _suite_missions() -> list[dict[str, Any]]:
    sa = leading_legs(shipped_missions(), SA_LEGS)
    rnd = random_missions(N_RANDOM, SUITE_SEED, n=RANDOM_WAYPOINTS)
    out = []
    for name, m in {**sa, **rnd}.items():
        src = f"baselines/missions/{name.split('_first')[0]}.json" if name in sa else "random"
        out.append({"name": name, "kind": m.kind, "source": src,
                    "waypoints": np.asarray(m.waypoints).tolist()})  # fmt: skip
    return out


def _placements(
    tier: str, named: Mapping[str, np.ndarray], seeds: Mapping[str, list[int]]
) -> dict[str, Any]:
    """Each item's placement: the one its episode-0 seed draws (``None`` without currents)."""
    cfg = tier_config(tier)
    if cfg.current_model == "none":
        return dict.fromkeys(named)
    names = list(named)
    venv = AUVWaypointVectorEnv(num_envs=len(names), config=cfg)
    venv.reset(seed=[seeds[n][0] for n in names], options={"missions": [named[n] for n in names]})
    p = venv.current_placements
    venv.close()
    assert p is not None
    return {n: [int(p[0][i]), float(p[1][i]), float(p[2][i]), int(p[3][i])]
            for i, n in enumerate(names)}  # fmt: skip


def _candidate_legs(rng: np.random.Generator) -> list[dict[str, Any]]:
    lo_x, hi_x, lo_y, hi_y = UncertaintyField.default().bounds
    out: list[dict[str, Any]] = []
    while len(out) < LEG_CANDIDATES:
        start = rng.uniform([lo_x, lo_y], [hi_x, hi_y])
        a = rng.uniform(-np.pi, np.pi)
        target = start + LEG_LENGTH * np.array([np.cos(a), np.sin(a)])
        heading = float(rng.uniform(-np.pi, np.pi))
        if lo_x <= target[0] <= hi_x and lo_y <= target[1] <= hi_y:
            out.append({"name": f"leg_{len(out)}", "start": start.tolist(),
                        "target": target.tolist(), "heading": heading})  # fmt: skip
    return out


def _tier_spec(
    tier: str, missions: list[dict[str, Any]], legs: list[dict[str, Any]]
) -> dict[str, Any]:
    mseeds = {m["name"]: episode_seeds(SUITE_SEED, m["name"], MISSION_EPISODES) for m in missions}
    lseeds = {g["name"]: episode_seeds(SUITE_SEED, g["name"], LEG_EPISODES) for g in legs}
    mplace = _placements(tier, {m["name"]: np.array(m["waypoints"]) for m in missions}, mseeds)
    lplace = _placements(
        tier, {g["name"]: np.array([g["start"], g["target"]]) for g in legs}, lseeds
    )
    return {
        "config": {k: v for k, v in tier_config(tier).__dict__.items() if k in _OVERRIDE_KEYS},
        "missions": {m["name"]: {"placement": mplace[m["name"]], "seeds": mseeds[m["name"]]}
                     for m in missions},
        "legs": [{**g, "placement": lplace[g["name"]], "seeds": lseeds[g["name"]]} for g in legs],
    }  # fmt: skip


_OVERRIDE_KEYS = ("current_model", "sigma", "current_strength", "current_strength_units")


def _content(missions: list[dict[str, Any]], legs: list[dict[str, Any]]) -> dict[str, Any]:
    return with_sha256({
        "suite_version": SUITE_VERSION,
        "command": "python -m baselines.suite define",
        "seed": SUITE_SEED,
        "mission_episodes": MISSION_EPISODES,
        "leg_episodes": LEG_EPISODES,
        "leg_max_time": LEG_MAX_TIME,
        "missions": missions,
        "tiers": {t: _tier_spec(t, missions, legs) for t in TIERS},
    })  # fmt: skip


def _blind_leg_ok(suite: Suite, log: Callable[[str], None]) -> list[str]:
    """The candidate legs the blind law completes in every tier and episode well in time."""
    ok: set[str] | None = None
    for tier in TIERS:
        cfg = track_config(suite, tier, "leg")
        limit = cfg.mission_time_limit(2) / LEG_TIME_FACTOR
        runs = run_items(
            blind_agent(tier), cfg, track_items(suite, tier, "leg"), suite.leg_episodes
        )
        good = {r.name for r in runs if r.reached_all.all() and r.time.max() <= limit}
        log(
            f"define: {tier}: blind law completes {len(good)} of {len(runs)} candidate legs within {limit:g}"
        )
        ok = good if ok is None else ok & good
    return [g.name for g in suite.legs[TIERS[0]] if g.name in (ok or set())]


def define_suite(log: Callable[[str], None] = print) -> dict[str, Any]:
    """The suite definition's content (missions, legs, placements, seeds per tier)."""
    missions = _suite_missions()
    legs = _candidate_legs(np.random.default_rng(SUITE_SEED))
    trial = suite_from_content(_content(missions, legs))
    keep = _blind_leg_ok(trial, log)[:N_LEGS]
    if len(keep) < N_LEGS:
        raise RuntimeError(
            f"only {len(keep)} of {LEG_CANDIDATES} candidate legs pass; need {N_LEGS}"
        )
    chosen = [g for g in legs if g["name"] in keep]
    content = _content(missions, chosen)
    content["leg_selection"] = (
        f"{LEG_CANDIDATES} candidate legs of length {LEG_LENGTH:g} (uniform start in the "
        f"default field's bounds, uniform direction and start heading, Generator seed "
        f"{SUITE_SEED}); kept: the first {N_LEGS} that the blind HJB law completes in every "
        f"tier and episode within 1/{LEG_TIME_FACTOR:g} of the time limit"
    )
    return with_sha256(content)


def reduced_suite(suite: Suite, missions: int = 1, legs: int = 1, episodes: int = 2) -> Suite:
    """``suite`` cut to its first ``missions`` missions, ``legs`` legs and ``episodes``
    episodes of each, in every tier (a rebuild of it reproduces a part of the references)."""
    return replace(
        suite,
        mission_episodes=min(episodes, suite.mission_episodes),
        leg_episodes=min(episodes, suite.leg_episodes),
        missions={t: ms[:missions] for t, ms in suite.missions.items()},
        legs={t: gs[:legs] for t, gs in suite.legs.items()},
    )


def _costs(runs: Sequence[ItemRun]) -> dict[str, list[float]]:
    return {r.name: [float(c) for c in r.mission_cost] for r in runs}


def rebuild_references(
    tier: str,
    suite: Suite | None = None,
    *,
    oracle_options: Mapping[str, Any] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """``tier``'s references content: the per-episode mission costs of the blind HJB law
    and of the oracle on every mission and leg of ``suite`` (default: the shipped suite).

    Both agents run through :func:`auv_gym.benchmark.runs.run_items`, exactly as a scored
    policy does. ``oracle_options`` go to :class:`baselines.oracle.HJBOracleAgent` (e.g.
    ``cache_dir``; default: its default resolution and disk cache).
    """
    tier = check_tier(tier)
    suite = suite or load_suite()
    say = log or (lambda _m: None)
    agents = {"blind": blind_agent(tier),
              "oracle": oracle_agent(**{"log": log, **ORACLE_OPTIONS.get(tier, {}),
                                        **(oracle_options or {})})}  # fmt: skip
    out: dict[str, Any] = {"suite_version": suite.version, "tier": tier,
                           "suite_sha256": suite.sha256}  # fmt: skip
    for name, agent in agents.items():
        out[name] = {}
        for track, k in (("mission", suite.mission_episodes), ("leg", suite.leg_episodes)):
            t0 = time.perf_counter()
            cfg = track_config(suite, tier, track)
            out[name][track] = _costs(run_items(agent, cfg, track_items(suite, tier, track), k))
            say(f"rebuild: {tier}: {name} on the {track}s: {time.perf_counter() - t0:.1f} s")
    out["agents"] = {"blind": repr(agents["blind"]), "oracle": repr(agents["oracle"])}
    return out


#: Relative tolerance of the oracle's rebuilt costs against the shipped ones (its legs are
#: solved to ``tol`` 1e-6 in value; on the same platform they reproduce exactly).
ORACLE_RTOL = 1e-6


def compare_references(content: Mapping[str, Any]) -> list[str]:
    """How a (full or reduced) rebuild differs from the shipped references of its tier:
    one line per mission or leg whose blind-law costs are not bit-identical or whose
    oracle costs differ by more than :data:`ORACLE_RTOL`; empty when they reproduce."""
    shipped = load_references(str(content["tier"]))
    out = []
    if content["suite_sha256"] != shipped.suite_sha256:
        out.append("the rebuild ran on another suite definition")
    for agent in ("blind", "oracle"):
        for track, table in content[agent].items():
            for name, costs in table.items():
                want = shipped.costs[agent][track][name][: len(costs)]
                got = np.asarray(costs, dtype=np.float64)
                same = (np.array_equal(got, want) if agent == "blind"
                        else np.allclose(got, want, rtol=ORACLE_RTOL, atol=0.0))  # fmt: skip
                if not same:
                    out.append(f"{content['tier']}: {agent} {track} {name}: "
                               f"max |diff| {np.max(np.abs(got - want)):.3g}")  # fmt: skip
    return out


def check_reduced(
    tier: str,
    missions: int = 1,
    legs: int = 1,
    episodes: int = 2,
    log: Callable[[str], None] | None = None,
    cache_dir: str | Path | None = None,
) -> list[str]:
    """Rebuild ``tier`` on :func:`reduced_suite` (the oracle solving afresh, in
    ``cache_dir`` or a temporary folder) and :func:`compare_references` with the shipped
    references: ``[]`` when they reproduce."""
    small = reduced_suite(load_suite(), missions, legs, episodes)
    with tempfile.TemporaryDirectory(prefix="auv_gym_rebuild_") as tmp:
        options = {"cache_dir": str(cache_dir or tmp)}
        return compare_references(rebuild_references(tier, small, oracle_options=options, log=log))


def write_references(content: Mapping[str, Any], out_dir: str | Path | None = None,
                     force: bool = False) -> Path:  # fmt: skip
    """Write a full rebuild's references atomically (to the package data by default);
    an existing file only with ``force``."""
    tier = str(content["tier"])
    suite = load_suite()
    refs: References = references_from_content(content)
    check_complete(refs, suite, tier, f"references of {tier}")
    path = references_path(tier) if out_dir is None else Path(out_dir) / f"{tier}.json"
    if path.exists() and not force:
        raise FileExistsError(f"{path} exists; pass force=True (--force) to replace it")
    command = "python -m baselines.suite rebuild --tiers " + tier
    write_json_atomic(path, with_sha256({**content, "command": command}))
    return path


def _log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m baselines.suite define|rebuild [--tiers ...] [--out DIR] [--force]``."""
    p = argparse.ArgumentParser(prog="python -m baselines.suite")
    p.add_argument("what", choices=("define", "rebuild"))
    p.add_argument("--tiers", default=",".join(TIERS))
    p.add_argument("--out", default=None)
    p.add_argument("--force", action="store_true")
    a = p.parse_args(argv)
    if a.what == "define":
        path = suite_dir() / "suite.json"
        if path.exists() and not a.force:
            raise SystemExit(f"{path} exists; pass --force to replace it")
        write_json_atomic(path, define_suite(_log))
        _log(f"wrote {path}")
        return 0
    for tier in [t.strip() for t in a.tiers.split(",") if t.strip()]:
        content = rebuild_references(tier, log=_log)
        _log(f"wrote {write_references(content, a.out, a.force)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
