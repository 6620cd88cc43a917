"""``auv-gym score POLICY --tier T|all``: any policy on the fixed suite ``waypoint-v1``.

``POLICY`` is one of

- an SB3 model ``.zip`` (PPO, SAC or TD3); its observation (``obs_mode``) is the one its
  training record ``<model>.json`` beside it names, else the model's observation space
  decides (2: ``paper``, 11: ``extended``); it acts through
  :class:`~baselines.sb3_predict.FastPredictor` (SB3's actions, without its per-call cost);
- ``module:callable`` or ``path/to/file.py:callable``: a policy on a batch of
  observations ``(n, d) -> (n,)`` or ``(n, 1)``, or an object with SB3's ``predict``; it
  acts on the ``--obs-mode`` observation (default ``paper``);
- ``HJB`` (the blind HJB feedback, solved for each tier's physics) or ``heading-law``.

It is scored by :func:`auv_gym.benchmark.evaluate` against the shipped references and the
run ends with one line per tier (:meth:`~auv_gym.benchmark.BenchmarkResult.summary_line`)::

    <tier>: score S [lo, hi], leg L [lo, hi], reached R %, cost C

``--out FILE.json`` keeps the results (refused if the file exists, unless ``--force``).
A POLICY that cannot be loaded (no such file, an empty or damaged zip, no such module, an
attribute that is not a policy) is a user error: one line on stderr, exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from auv_gym.config import AUVConfig
from baselines.cli.args import UsageError, claim_new_file, set_torch_threads

#: The policies ``auv-gym score`` knows by name (lower case) -> their display name.
NAMED_POLICIES = {"hjb": "HJB", "heading-law": "heading-law"}


@dataclass(frozen=True)
class LoadedPolicy:
    """A policy ready for the suite: ``build(tier_config)`` gives what ``evaluate`` runs."""

    name: str
    obs_mode: str
    build: Callable[[AUVConfig], Any]
    source: str
    record: dict[str, Any] | None = None
    #: Observation fields beside ``obs_mode`` (from a model's record: e.g. a patch's size).
    obs_config: dict[str, Any] = field(default_factory=dict)
    #: The user's Python file (``module:callable``, ``file.py:callable``): an exception
    #: raised in it while scoring is the user's, told in one line (:func:`score_tiers`).
    code_file: str | None = None


def _from_agent(agent: Any, source: str, record: dict[str, Any] | None = None) -> LoadedPolicy:
    """A :class:`~baselines.evaluation.Agent` as a :class:`LoadedPolicy`."""
    obs_config = dict(agent.obs_config)
    return LoadedPolicy(agent.name, agent.obs_mode, agent.build, source, record, obs_config)


def load_zip(path: Path) -> LoadedPolicy:
    """An SB3 model file (its algorithm and observation from its training record)."""
    import json

    from baselines.aggregate.multiseed import model_agent
    from baselines.sb3_predict import FastPredictor

    if not path.is_file():
        raise UsageError(f"POLICY {str(path)!r}: no model file there")
    try:
        agent = model_agent(path.stem, path)
    except ImportError as exc:  # the core install: SB3 is the learn extra
        raise UsageError(f"POLICY {str(path)!r}: {exc}") from exc
    except (ValueError, OSError, EOFError, KeyError) as exc:
        raise UsageError(f"POLICY: {exc}") from exc
    sidecar = path.with_suffix(".json")
    record = json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.is_file() else None
    loaded = _from_agent(agent, str(path), record)
    return replace(loaded, build=lambda cfg: FastPredictor(agent.build(cfg)))


def _import(target: str) -> Any:
    """The module of ``module`` or ``path/file.py``."""
    if target.endswith(".py"):
        file = Path(target)
        if not file.is_file():
            raise UsageError(f"POLICY: no Python file {target!r}")
        spec = importlib.util.spec_from_file_location(f"_auv_gym_policy_{file.stem}", file)
        if spec is None or spec.loader is None:
            raise UsageError(f"POLICY: cannot import {target!r}")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        return module
    if os.getcwd() not in sys.path:  # a console script's path lacks it, unlike python -m
        sys.path.insert(0, os.getcwd())
    try:
        return importlib.import_module(target)
    except ImportError as exc:
        raise UsageError(f"POLICY: cannot import module {target!r} ({exc})") from exc


def load_callable(spec: str, obs_mode: str) -> LoadedPolicy:
    """``module:callable`` or ``path/file.py:callable``: a batch policy or a predictor."""
    target, _, attr = spec.rpartition(":")
    if not target or not attr:
        raise UsageError(f"POLICY {spec!r}: give 'module:callable' or 'file.py:callable'")
    module = _import(target)
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise UsageError(f"POLICY {spec!r}: {target!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj) and not callable(getattr(obj, "predict", None)):
        raise UsageError(
            f"POLICY {spec!r}: {attr!r} is of type {type(obj).__name__}, not a callable "
            "(obs batch -> actions) or an object with predict()"
        )
    policy, code_file = obj, getattr(module, "__file__", None)
    return LoadedPolicy(attr, obs_mode, lambda _cfg: policy, spec, code_file=code_file)


def _raised_in(exc: BaseException, file: str) -> bool:
    """Whether the traceback of ``exc`` passes through ``file`` (the user's code)."""
    import traceback

    want = os.path.abspath(file)
    return any(
        os.path.abspath(f.f_code.co_filename) == want
        for f, _ in traceback.walk_tb(exc.__traceback__)
    )


def load_policy(spec: str, obs_mode: str | None = None) -> LoadedPolicy:
    """``POLICY`` of the command line (module docstring); ``obs_mode`` only for callables."""
    if spec.lower() in NAMED_POLICIES:
        from baselines.evaluation.agents import Agent

        if obs_mode not in (None, "paper"):
            raise UsageError(f"--obs-mode: {spec} acts on the paper observation")
        name = NAMED_POLICIES[spec.lower()]
        agent = Agent.hjb(name) if name == "HJB" else Agent.heading_law(name)
        return _from_agent(agent, spec)
    if spec.endswith(".zip"):
        if obs_mode is not None:
            raise UsageError("--obs-mode is for callables; a model's is in its training record")
        return load_zip(Path(spec))
    if ":" in spec:
        return load_callable(spec, obs_mode or "paper")
    raise UsageError(
        f"POLICY {spec!r} is not a model .zip, 'module:callable', 'file.py:callable', "
        f"or one of {sorted(NAMED_POLICIES.values())}"
    )


def parse_tiers(text: str, flag: str = "--tier") -> list[str]:
    """``all`` or comma-separated tier names (or their letters a..d), in suite order."""
    from auv_gym.benchmark import INFORMATIVE_TIERS, TIERS

    letters = {chr(ord("a") + i): t for i, t in enumerate(TIERS)}
    wanted = [x.strip().lower() for x in text.split(",") if x.strip()]
    if wanted == ["all"]:
        return list(TIERS)
    names = [letters.get(x, x) for x in wanted]
    known = (*TIERS, *INFORMATIVE_TIERS)  # the informative tiers only by name, not in 'all'
    bad = [x for x in names if x not in known]
    if not names or bad:
        what = f"unknown tier {bad[0]!r}" if bad else f"no tier in {text!r}"
        raise UsageError(
            f"{flag}: {what}; give 'all' or comma-separated tiers of {list(known)} (or a..d)"
        )
    if len(set(names)) < len(names):
        raise UsageError(f"{flag}: a tier is given twice in {text!r}")
    return [t for t in known if t in names]


def score_tiers(
    policy: LoadedPolicy, tiers: list[str], episodes: int | None, seed: int | None
) -> dict[str, Any]:
    """``{tier: BenchmarkResult}`` of ``policy`` (built once per tier's physics)."""
    from auv_gym.benchmark import evaluate, tier_physics

    out = {}
    for tier in tiers:
        try:
            predictor = policy.build(tier_physics(tier))
            out[tier] = evaluate(predictor, tier=tier, obs_mode=policy.obs_mode,
                                 episodes=episodes, seed=seed,
                                 obs_config=policy.obs_config or None,
                                 torch_threads=None)  # --torch-threads set them  # fmt: skip
        except Exception as exc:  # the user's policy failed: one line, not a traceback
            if policy.code_file is None or not _raised_in(exc, policy.code_file):
                raise  # the library's own failure: a bug, with its traceback
            raise UsageError(
                f"policy {policy.source} raised {type(exc).__name__}: {exc} "
                "(AUV_GYM_DEBUG=1 shows the traceback)"
            ) from exc
    return out


def results_document(
    policy: LoadedPolicy, results: dict[str, Any], argv: list[str], wall_s: float
) -> dict[str, Any]:
    """The JSON of ``--out``: the policy, the command and each tier's result."""
    import datetime

    from auv_gym.benchmark import SUITE_VERSION

    return {
        "suite_version": SUITE_VERSION,
        "policy": policy.source,
        "agent": policy.name,
        "obs_mode": policy.obs_mode,
        "command": shlex.join(["auv-gym", *argv]),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "wall_time_s": round(wall_s, 1),
        "training_seed": (policy.record or {}).get("seed"),
        "results": {tier: r.to_dict() for tier, r in results.items()},
    }


def cmd_score(args: argparse.Namespace) -> None:
    t0 = time.perf_counter()
    if args.out is None:
        _score(args, None, t0)
        return
    with claim_new_file(args.out, args.force, ".json") as out:  # held through the write
        _score(args, out, t0)


def _score(args: argparse.Namespace, out: Path | None, t0: float) -> None:
    from auv_gym.io import write_json_atomic

    tiers = parse_tiers(args.tier)
    policy = load_policy(args.policy, args.obs_mode)
    if policy.source.endswith(".zip"):
        set_torch_threads(args.torch_threads)
    if sys.stderr.isatty():  # progress for a person; piped, stderr holds only an error line
        print(f"scoring {policy.source} ({policy.obs_mode} observation) on {', '.join(tiers)}",
              file=sys.stderr, flush=True)  # fmt: skip
    results = score_tiers(policy, tiers, args.episodes, args.seed)
    if out is not None:
        doc = results_document(policy, results, list(args.argv), time.perf_counter() - t0)
        write_json_atomic(out, doc)
    for result in results.values():
        print(result.summary_line())


def add_score_parser(sub: Any) -> None:
    """``auv-gym score``'s arguments."""
    from baselines.cli.args import nonneg_int, positive_int

    p = sub.add_parser("score", help="score a policy on the suite (an SB3 .zip or module:callable)")
    p.add_argument("policy", metavar="POLICY",
                   help="an SB3 model .zip, module:callable, path/file.py:callable, HJB or "
                   "heading-law")  # fmt: skip
    p.add_argument("--tier", default="all",
                   help="calm, currents, noisy, strong (or a..d), comma-separated, or all "
                   "(default: all); or informative, informative-short, informative-long")  # fmt: skip
    p.add_argument(
        "--episodes",
        type=positive_int,
        default=None,
        help="episodes per tier (default: the whole suite)",
    )
    p.add_argument(
        "--seed",
        type=nonneg_int,
        default=None,
        help="sample a stochastic SB3 policy's actions with this seed (default: "
        "deterministic actions; the episodes are always the suite's)",
    )
    p.add_argument(
        "--obs-mode", default=None, help="the observation a callable acts on (default: paper)"
    )
    p.add_argument("--out", default=None, help="write the results to this .json file")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--torch-threads", type=positive_int, default=1, help="torch threads")
    p.set_defaults(func=cmd_score)
