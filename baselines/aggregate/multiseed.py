"""Multi-seed evaluation: trained models per seed -> per-seed reports -> the score table.

Each seed's model (a training run folder ``<agent>-s<seed>/model.zip``, as
``auv-gym sweep`` / ``baselines.training`` write them) is evaluated beside the blind HJB and
the oracle (:func:`evaluate_seed`, one :class:`~baselines.sweep.Task` per seed, so a
sweep backend spreads them and a rerun skips the finished ones). Episode seeds depend on
the evaluation seed and the mission only (common random numbers,
:func:`baselines.evaluation.episode_seeds`), so every seed's model meets the same
headings, currents and noise, and the blind HJB and oracle costs are the same in every
report; the oracle's solved legs are cached on disk and shared. :func:`seed_table`
reads the reports back into one :class:`~baselines.aggregate.table.ScoreTable`
(agent ``<agent>``, seed ``<seed>``) for :func:`baselines.aggregate.aggregate`.

Agents are given as JSON-able specs ``{"fn": "module:callable", "kwargs": {...},
"obs_mode": "paper"}`` (``fn`` ``"hjb"``: :meth:`Agent.hjb`); the defaults are the blind
HJB feedback and :class:`baselines.oracle.HJBOracleAgent`.
"""

from __future__ import annotations

import json
import math
import os
import sys
import zipfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from auv_gym.files import open_regular, read_text
from auv_gym.validation import require_extra
from baselines.aggregate.table import SEED_SUFFIX, ScoreTable, merge, read_report, split_agent
from baselines.evaluation import evaluate, write_report
from baselines.evaluation.agents import BENCHMARK_SETTINGS, ORACLE_AGENT, REFERENCE_AGENT, Agent
from baselines.evaluation.missions import random_missions, shipped_missions
from baselines.sweep.engine import run_sweep
from baselines.sweep.tasks import Task, resolve
from baselines.training.args import ALGOS

TASK_FN = "baselines.aggregate.multiseed:evaluate_seed"
GROUP_TASK_FN = "baselines.aggregate.multiseed:evaluate_seeds"
#: Evaluation settings with currents (where the oracle's headroom is positive).
DEFAULT_SETTINGS = ("b_gp_current", "c_gp_sigma025", "d_strong_currents")
DEFAULT_BLIND: dict[str, Any] = {"fn": "hjb"}
DEFAULT_ORACLE: dict[str, Any] = {"fn": "baselines.oracle:HJBOracleAgent", "kwargs": {}}
#: Where per-seed reports go inside a multi-seed output folder.
REPORTS = "reports"


def _zip_algo(model: Path) -> str | None:
    """The algorithm an SB3 zip was saved by: the module of its policy class in the zip's
    ``data`` (``stable_baselines3.sac.policies`` -> ``sac``; PPO's policies live in
    ``stable_baselines3.common``); ``None`` where the file does not say."""
    try:
        with open_regular(model) as fh, zipfile.ZipFile(fh) as zf:
            data = json.loads(zf.read("data"))
        module = str(data["policy_class"]["__module__"])
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile):
        return None
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in ALGOS:
        return parts[1]
    return "ppo" if module.startswith("stable_baselines3.common") else None


def _algo(model: Path, record: Mapping[str, Any], agent: str) -> str:
    """The record's ``algo``, else what the zip says, else the name's prefix, else PPO."""
    algo = str(record.get("algo") or "").lower()
    if not algo:
        prefix = agent.split("-")[0].lower()
        algo = _zip_algo(model) or (prefix if prefix in ALGOS else "ppo")
    if algo not in ALGOS:
        raise ValueError(f"{model}: algorithm {algo!r} is not one of {list(ALGOS)}")
    return algo


def _record(model: Path) -> dict[str, Any]:
    path = model.with_suffix(".json")
    if not path.exists():  # a folder or FIFO there is refused by read_text, not ignored
        return {}
    try:
        rec = json.loads(read_text(path))
    except ValueError as exc:
        raise ValueError(f"{path}: not a readable training record ({exc})") from None
    return rec if isinstance(rec, dict) else {}


def model_agent(name: str, model: str | os.PathLike[str]) -> Any:
    """An :class:`~baselines.evaluation.Agent` of a saved SB3 PPO / SAC / TD3 model; the
    algorithm and observation from its record ``model.json`` (else the name, the space)."""
    sb3 = require_extra("stable_baselines3", "learn", "a saved SB3 model")

    path = Path(model)
    if not path.is_file():
        raise ValueError(f"model: no model file at {path}")
    record = _record(path)
    algo = _algo(path, record, name)
    try:
        if algo == "ppo":  # the evaluation's own loader (observation fields from the record)
            return Agent.ppo(name, path)
        cls: Any = {"sac": sb3.SAC, "td3": sb3.TD3}[algo]
        with open_regular(path) as fh:
            loaded = cls.load(fh, device="cpu")
    except (ValueError, OSError, EOFError, KeyError, AttributeError, RuntimeError) as exc:
        raise ValueError(f"{path}: cannot load an SB3 {algo.upper()} model ({exc})") from None
    obs_mode = (record.get("env_kwargs") or {}).get("obs_mode")
    agent = Agent.fixed(name, loaded, obs_mode)
    return Agent(agent.name, agent.obs_mode, agent.build, f"{algo.upper()} {path}")


def spec_agent(name: str, spec: Mapping[str, Any]) -> Any:
    """The :class:`~baselines.evaluation.Agent` of a spec (module docstring)."""

    if not isinstance(spec, Mapping) or "fn" not in spec:
        raise ValueError(f"agent {name!r}: a spec needs 'fn' ('module:callable' or 'hjb')")
    unknown = set(spec) - {"fn", "kwargs", "obs_mode"}
    if unknown:
        raise ValueError(f"agent {name!r}: unknown spec fields {sorted(unknown)}")
    kwargs = dict(spec.get("kwargs") or {})
    if spec["fn"] == "hjb":
        return Agent.hjb(name, **kwargs)
    predictor = resolve(str(spec["fn"]))(**kwargs)
    return Agent(name, str(spec.get("obs_mode", "paper")), lambda _cfg: predictor, str(spec["fn"]))


def _missions(
    missions: Mapping[str, Any] | None, max_sa: int | None, random: int, mission_seed: int
) -> dict[str, Any]:

    if missions is not None:
        out: dict[str, Any] = {str(k): v for k, v in missions.items()}
    elif max_sa == 0:
        out = {}
    else:
        out = dict(list(shipped_missions().items())[:max_sa])
    out.update(random_missions(random, mission_seed) if random else {})
    if not out:
        raise ValueError("missions: none (give missions, max_sa != 0 or random > 0)")
    return out


def _settings(names: Sequence[str]) -> list[Any]:

    by = {s.name: s for s in BENCHMARK_SETTINGS}
    bad = [n for n in names if n not in by]
    if bad or not names:
        raise ValueError(f"settings: {bad or names} not among {sorted(by)}")
    return [by[n] for n in names]


def evaluate_seed(
    model: str,
    agent: str,
    out: str,
    **options: Any,
) -> dict[str, Any]:
    """Evaluate one seed's model (named ``agent``, ``<name>-s<seed>``) with the blind agent
    and the oracle; write the report to ``<out>/<agent>/``; return its per-(setting,
    mission) scores as ``rows`` ``[setting, agent, seed, mission, score]`` (NaN: None).
    ``options``: :func:`evaluate_seeds`'s keywords."""
    return evaluate_seeds({agent: model}, out, name=agent, **options)


def evaluate_seeds(
    models: Mapping[str, str],
    out: str,
    *,
    name: str,
    settings: Sequence[str] = DEFAULT_SETTINGS,
    episodes: int = 16,
    seed: int = 0,
    missions: Mapping[str, Any] | None = None,
    max_sa: int | None = None,
    random: int = 0,
    mission_seed: int = 0,
    blind: Mapping[str, Any] | None = None,
    oracle: Mapping[str, Any] | None = None,
    fixed_current: bool = True,
    figures: bool = False,
) -> dict[str, Any]:
    """Evaluate several seeds' models (``agent name -> model.zip``, names
    ``<name>-s<seed>``) in one evaluation beside one run of the blind agent and of the
    oracle (every agent meets the same episodes: common random numbers, so this gives
    the scores of one evaluation per seed at the cost of one blind and one oracle run);
    write the report to ``<out>/<name>/``; return ``rows`` as :func:`evaluate_seed`.

    ``missions``: name -> ``(n, 2)`` waypoints (default: the shipped missions, the first
    ``max_sa``), plus ``random`` random missions drawn from ``mission_seed``.
    """

    bad = [a for a in models if not SEED_SUFFIX.match(a)]
    if bad or not models:
        raise ValueError(f"agent must be named '<agent>-s<seed>'; got {bad or 'no model'!r}")
    agents = {a: model_agent(a, m) for a, m in models.items()}
    agents[REFERENCE_AGENT] = spec_agent(REFERENCE_AGENT, blind or DEFAULT_BLIND)
    agents[ORACLE_AGENT] = spec_agent(ORACLE_AGENT, oracle or DEFAULT_ORACLE)
    ev = evaluate(agents, _missions(missions, max_sa, random, mission_seed), _settings(settings),
                  episodes, seed, progress=False, fixed_current=fixed_current)  # fmt: skip
    folder = Path(out) / name
    extra = {
        "multiseed": {
            "models": {a: str(m) for a, m in models.items()},
            "agent": name,
            "blind": blind or DEFAULT_BLIND,
            "oracle": oracle or DEFAULT_ORACLE,
        }
    }
    write_report(ev, folder, figures=figures, echo=False, extra=extra)
    wanted = {split_agent(a) for a in models}
    rows = [[k[0], k[1], k[2], k[3], None if math.isnan(v) else v]
            for k, v in read_report(folder).scores.items() if (k[1], k[2]) in wanted]  # fmt: skip
    return {"report": str(folder), "agent": name, "rows": rows}


def discover_runs(paths: Iterable[str | os.PathLike[str]]) -> dict[str, Path]:
    """``<agent>-s<seed>`` -> ``model.zip`` of each run folder in ``paths`` (a run folder,
    or a folder of run folders); a ``ValueError`` names a folder without models or a
    run whose name has no seed suffix."""
    out: dict[str, Path] = {}
    for p in map(Path, paths):
        if (p / "model.zip").is_file():
            runs = [p]
        elif p.is_dir():
            runs = sorted(d for d in p.iterdir() if (d / "model.zip").is_file())
        else:
            raise ValueError(f"runs: {p} is not a folder")
        if not runs:
            raise ValueError(f"runs: {p} holds no run folder with a model.zip")
        for run in runs:
            if not SEED_SUFFIX.match(run.name):
                raise ValueError(f"runs: {run} is not named '<agent>-s<seed>'")
            if run.name in out:
                raise ValueError(f"runs: {run.name} found twice ({out[run.name].parent}, {run})")
            out[run.name] = run / "model.zip"
    return out


def seed_tasks(models: Mapping[str, str | os.PathLike[str]], out: str | os.PathLike[str],
               *, group: bool = False, **options: Any) -> list[Any]:  # fmt: skip
    """One :func:`evaluate_seed` task per model, keyed by its agent name, or with
    ``group`` one :func:`evaluate_seeds` task per agent (all its seeds in one evaluation),
    keyed by the agent; reports under ``<out>/reports``; ``options`` are their keywords."""

    reports = str(Path(out) / REPORTS)
    if not group:
        return [Task(name, TASK_FN, {"model": str(path), "agent": name, "out": reports,
                                     **options}) for name, path in models.items()]  # fmt: skip
    groups: dict[str, dict[str, str]] = {}
    for name, path in models.items():
        groups.setdefault(split_agent(name)[0], {})[name] = str(path)
    return [Task(base, GROUP_TASK_FN, {"models": ms, "name": base, "out": reports, **options})
            for base, ms in groups.items()]  # fmt: skip


def seed_table(out: str | os.PathLike[str]) -> ScoreTable:
    """The score table of every per-seed report under ``<out>/reports``."""
    folder = Path(out) / REPORTS
    reports = sorted(d for d in folder.iterdir() if (d / "scores.csv").is_file()) \
        if folder.is_dir() else []  # fmt: skip
    if not reports:
        raise ValueError(f"{folder}: no per-seed report (run the evaluation first)")
    return merge(read_report(r) for r in reports)


def run_multiseed(
    models: Mapping[str, str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    backend: str = "process",
    workers: int | None = 1,
    address: str | None = None,
    retries: int = 1,
    log: IO[str] | None = sys.stderr,
    group: bool = False,
    **options: Any,
) -> ScoreTable:
    """Evaluate every seed (a resumable sweep in ``out``; ``group``: one evaluation per
    agent holding all its seeds), then :func:`seed_table`."""

    tasks = seed_tasks(models, out, group=group, **options)
    report = run_sweep(tasks, out, backend=backend,
                       workers=workers, address=address, retries=retries, log=log)  # fmt: skip
    if not report.ok:
        raise RuntimeError(f"multiseed: evaluations failed for {report.failed}; see "
                           f"{Path(out) / 'failures.json'}")  # fmt: skip
    return seed_table(out)
