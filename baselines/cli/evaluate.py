"""``auv-gym evaluate --full``: the full evaluation (the benchmark tiers, its agents and the
oracle's share of the run); without ``--full``, ``auv-gym evaluate`` scores the shipped
agents on the suite (:mod:`baselines.cli.suite`).

The settings are :data:`baselines.evaluation.BENCHMARK_SETTINGS`: the three Fig. 6 cases
(``a``, ``b``, ``c``) and the strong-current tier (``d``, RMS 0.8 v). The agents are named
in ``--agents``: ``HJB`` (the paper's blind feedback), ``heading-law`` (``clip(3 phi)``),
``compensating`` (the privileged current-compensating law), ``PPO-<name>`` (the shipped
``ppo_<name>.zip``), ``PPO-*`` (every shipped PPO model), a model ``.zip`` path, and
``oracle`` (the world-frame HJB feedback in the episode's true current: the per-leg
optimum, blind to the next waypoint, so an agent may score slightly above 1).

The headline cost is the mission cost: a completed mission's eq.-9 cost, and for a failed
one (lost or time limit) the charge ``(1 + eps) T_max + boundary_penalty``; the eq.-9
cost, the reached-all and time-limit rates are reported beside it.

With the oracle, every mission meets one fixed current placement per setting (episode 0's,
recorded in ``summary.json``) and the noise varies per episode, so the oracle's solves are
per (setting, mission, leg) and cached on disk. By default it runs on the first
``--oracle-legs`` legs of the SA-planned missions, as extra missions that every agent runs
too (so its score is paired), and only in the current tiers ``--oracle-settings`` (default
``b,d``: GP currents at RMS 0.4 v and 0.8 v, sigma 0.05; at sigma = 0.25 a leg's solve
takes 5-25 s instead of 0.5-4 s, as the stronger diffusion slows the sweeps' contraction);
``--all-legs`` runs it on every leg of every mission in every setting, with more episodes.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from baselines.cli.args import PACKAGE_DIR, UsageError, check_out_dir, claim, set_torch_threads

#: Defaults of ``auv-gym evaluate --full`` (the full evaluation).
DEFAULT_EPISODES = 16
#: Episodes per mission under ``--full --all-legs``.
FULL_EPISODES = 64
DEFAULT_SETTINGS = "a,b,c,d"
DEFAULT_AGENTS = "HJB,heading-law,compensating,PPO-*,oracle"
DEFAULT_RANDOM_MISSIONS = 2
DEFAULT_REPORT_DIR = "reports/evaluation"
#: Legs of each SA-planned mission the oracle runs by default.
DEFAULT_ORACLE_LEGS = 2
#: Settings the oracle runs in by default (the 0.4 v and 0.8 v current tiers).
DEFAULT_ORACLE_SETTINGS = "b,d"
#: Defaults of ``auv-gym evaluate --full`` where the suite (without ``--full``) has its own
#: or none; the parser leaves them ``None`` and :func:`full_defaults` fills them in.
FULL_DEFAULTS: dict[str, Any] = {
    "agents": DEFAULT_AGENTS, "out": DEFAULT_REPORT_DIR, "seed": 0,
    "random": DEFAULT_RANDOM_MISSIONS, "mission_seed": 0, "oracle_legs": DEFAULT_ORACLE_LEGS,
    "oracle_settings": DEFAULT_ORACLE_SETTINGS, "oracle_n_theta": 64, "oracle_cache_dir": "",
}  # fmt: skip
#: The agents that are not model files, by lower-case name (aliases included).
BUILTIN_AGENTS = {"hjb": "HJB", "heading-law": "heading-law", "heading": "heading-law",
                  "compensating": "compensating", "oracle": "oracle"}  # fmt: skip
#: Shipped PPO models listed first by ``PPO-*`` (the rest follow in name order).
PPO_FIRST = ("paper", "extended")


def full_defaults(args: argparse.Namespace) -> argparse.Namespace:
    """``args`` with every option left ``None`` set to its :data:`FULL_DEFAULTS` value."""
    for name, value in FULL_DEFAULTS.items():
        if getattr(args, name, None) is None:
            setattr(args, name, value)
    return args


def benchmark_settings(names: str, flag: str = "--settings") -> list[Any]:
    """The settings ``names`` (comma-separated ``a``..``d`` or full names) in that order;
    errors name ``flag``."""
    from baselines.evaluation import BENCHMARK_SETTINGS

    by_name = {s.name: s for s in BENCHMARK_SETTINGS}
    by_name.update({s.name.split("_")[0]: s for s in BENCHMARK_SETTINGS})  # "a" .. "d"
    wanted = [x.strip() for x in names.split(",") if x.strip()]
    if not wanted:
        raise UsageError(f"{flag} must name at least one of {sorted(by_name)}; got {names!r}")
    out = []
    for n in wanted:
        if n not in by_name:
            raise UsageError(f"{flag}: unknown setting {n!r}; allowed: {sorted(by_name)}")
        if by_name[n] in out:
            raise UsageError(f"{flag}: {by_name[n].name} given twice in {names!r}")
        out.append(by_name[n])
    return out


def missions_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The missions of ``--missions-dir`` / ``--max-sa`` / ``--random`` / ``--mission-seed``."""
    from baselines.evaluation import MANIFEST, MISSIONS_DIR, random_missions, shipped_missions

    folder = Path(args.missions_dir) if args.missions_dir is not None else MISSIONS_DIR
    if not folder.is_dir():
        raise UsageError(f"--missions-dir {str(folder)!r} is not a folder")
    if not [p for p in folder.glob("*.json") if p.name != MANIFEST]:
        raise UsageError(f"--missions-dir {str(folder)!r} holds no mission (*.json) files")
    missions: dict[str, Any] = {}
    if args.max_sa != 0:
        missions = dict(shipped_missions(folder))
        if args.max_sa is not None:
            missions = dict(list(missions.items())[: args.max_sa])
    missions.update(random_missions(args.random, args.mission_seed))
    if not missions:
        raise UsageError("no missions: use SA missions (--max-sa > 0) or pass --random N")
    return missions


def model_records(paths: dict[str, Path | None]) -> dict[str, Any]:
    """Agent name -> the JSON record beside its model file (where there is one)."""
    import json

    from auv_gym.files import read_text

    out = {}
    for name, path in paths.items():
        sidecar = None if path is None else path.with_suffix(".json")
        if sidecar is not None and sidecar.exists():
            out[name] = json.loads(read_text(sidecar))
    return out


def shipped_ppo(models: Path) -> dict[str, Path]:
    """``{"PPO-<name>": models/ppo_<name>.zip}`` of every PPO model in ``models``."""
    found = {p.stem.removeprefix("ppo_"): p for p in sorted(models.glob("ppo_*.zip"))}
    order = [n for n in PPO_FIRST if n in found] + [n for n in found if n not in PPO_FIRST]
    return {f"PPO-{n}": found[n] for n in order}


def agent_paths(names: str, models_dir: str | None) -> dict[str, Path | None]:
    """Agent name -> model file (``None`` for the built-in agents), every file checked."""
    models = Path(models_dir) if models_dir is not None else PACKAGE_DIR / "models"
    wanted = [x.strip() for x in names.split(",") if x.strip()]
    if not wanted:
        raise UsageError(f"--agents must name at least one agent; got {names!r}")
    out: dict[str, Path | None] = {}
    for n in wanted:
        if n.lower() in BUILTIN_AGENTS:
            found: dict[str, Path | None] = {BUILTIN_AGENTS[n.lower()]: None}
        elif n.endswith(".zip"):
            found = {Path(n).stem: Path(n)}
        elif n in ("PPO-*", "ppo-*"):
            found = dict(shipped_ppo(models))
            if not found:
                _no_models(n, models, models_dir)
        elif n.startswith(("PPO-", "ppo-")):
            name = n[4:]
            found = {f"PPO-{name}": models / f"ppo_{name}.zip"}
        else:
            raise UsageError(
                f"--agents: {n!r} is not one of {sorted(set(BUILTIN_AGENTS.values()))}, "
                f"PPO-<name> (a shipped ppo_<name>.zip), PPO-* or a .zip"
            )
        for name, path in found.items():
            if path is not None:
                check_model_file(n, path)
            if name in out:
                raise UsageError(f"--agents: {name} given twice in {names!r}")
            out[name] = path
    return out


def _no_models(item: str, models: Path, models_dir: str | None) -> None:
    flag = f"--models-dir {models_dir!r}" if models_dir is not None else "the shipped models"
    if not models.is_dir():
        raise UsageError(f"--agents {item}: {flag}: {models} is not a folder")
    raise UsageError(f"--agents {item}: no models match in {models} (no ppo_*.zip files)")


def check_model_file(item: str, path: Path) -> None:
    """``path`` must be a regular, non-empty zip file (a saved stable-baselines3 model),
    else a :class:`UsageError` naming the ``--agents`` item and the file."""
    import zipfile

    from auv_gym.files import check_regular

    try:
        st = path.stat()
        check_regular(path, st.st_mode)
    except FileNotFoundError:
        raise UsageError(f"--agents: {item}: no model file at {path}") from None
    except (IsADirectoryError, ValueError) as exc:
        raise UsageError(f"--agents: cannot load {path}: {exc}") from None
    if st.st_size == 0:
        raise UsageError(f"--agents: cannot load {path}: it is empty (0 bytes), not a model")
    if not zipfile.is_zipfile(path):
        raise UsageError(
            f"--agents: cannot load {path}: not a zip archive (a model saved by stable-baselines3)"
        )


def build_agents(paths: dict[str, Path | None], oracle: dict[str, Any]) -> dict[str, Any]:
    """The :class:`~baselines.evaluation.Agent` of each name; ``oracle``: its options."""
    from baselines.aggregate.multiseed import model_agent
    from baselines.evaluation import Agent

    builtin: dict[str, Any] = {"HJB": Agent.hjb, "heading-law": Agent.heading_law,
               "compensating": Agent.compensating}  # fmt: skip
    agents = {}
    for name, path in paths.items():
        if name == "oracle":
            agents[name] = Agent.oracle(**oracle)
        elif path is None:
            agents[name] = builtin[name]()
        else:
            try:
                agents[name] = model_agent(name, path)  # PPO / SAC / TD3 by its record
            except (ValueError, OSError, EOFError, KeyError) as exc:  # a damaged zip
                raise UsageError(f"--agents: cannot load {path}: {exc}") from exc
    return agents


def oracle_share(
    args: argparse.Namespace, missions: dict[str, Any], settings: list[Any]
) -> tuple[dict[str, Any], dict[str, list[str]], dict[str, list[str]], str]:
    """``(missions, agent_missions, agent_settings, note)`` of a run with the oracle."""
    from baselines.evaluation import SA_PLANNED, oracle_plan

    if args.all_legs:
        return dict(missions), {}, {}, "The oracle ran every leg of every mission."
    sa = {m: src for m, src in missions.items() if getattr(src, "kind", "") == SA_PLANNED}
    pool = sa or missions
    cut_all, chosen = oracle_plan(pool, "oracle", legs=args.oracle_legs)
    cut = {m: cut_all[m] for m in chosen["oracle"]}
    wanted = {s.name for s in benchmark_settings(args.oracle_settings, "--oracle-settings")}
    names = [s.name for s in settings if s.name in wanted]
    if not names:
        raise UsageError(
            f"--oracle-settings {args.oracle_settings!r}: none of them is in --settings "
            f"{args.settings!r}"
        )
    kind = "SA-planned" if sa else "listed"
    labels = ", ".join(s.label for s in settings if s.name in names)
    note = (
        f"The oracle ran the first {args.oracle_legs} legs of the {len(pool)} {kind} "
        f"missions (as missions {', '.join(f'`{m}`' for m in cut)}, which every agent ran "
        f"too), in {labels} only; `auv-gym evaluate --full --all-legs` runs it on every leg of every "
        f"mission in every setting."
    )
    return {**missions, **cut}, {"oracle": list(cut)}, {"oracle": names}, note


def oracle_options(args: argparse.Namespace) -> dict[str, Any]:
    """:class:`~baselines.oracle.HJBOracleAgent`'s options from the command line."""
    cache_dir = args.oracle_cache_dir or None
    if cache_dir is not None:
        check_out_dir(cache_dir, "--oracle-cache-dir")
    return {"h": args.oracle_h, "n_theta": args.oracle_n_theta, "cache": True,
            "cache_dir": cache_dir, "log": None if args.quiet else _log}  # fmt: skip


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def oracle_note(options: dict[str, Any]) -> str:
    """The table's sentence on the oracle's resolution and cache."""
    from auv_gym.hjb import default_cache_dir
    from auv_gym.hjb.world.solver import DEFAULT_N_THETA, DEFAULT_TOL

    h, nt = options["h"], options["n_theta"]
    res = "the default" if (h, nt) == (None, DEFAULT_N_THETA) else "a chosen"
    step = "h = 0.025 (0.05 at σ = 0.25)" if h is None else f"h = {h:g}"
    return (
        f"Oracle: the world-frame HJB feedback, the per-leg optimum (`solve_leg`, {res} "
        f"resolution {step}, {nt} headings, margin max(0.5, 10 σ) clipped to the r_max "
        f"disc, handover to the relative HJB feedback within max(δ, σ²/v) of the target, "
        f"tol {DEFAULT_TOL:g}), solved once per (setting, mission, leg) in the mission's "
        f"fixed current and cached in `{options['cache_dir'] or default_cache_dir()}`."
    )


def existing_report(out: Path, force: bool) -> list[Path]:
    """The report files ``out`` already holds. Without ``force`` there must be none (a
    :class:`UsageError` naming the folder and the flag, before any work is done); with it
    they are returned (:func:`~baselines.evaluation.write_report` replaces them once the
    new report is complete)."""
    from baselines.evaluation.report import REPORT_FIGURES, REPORT_FILES

    if not out.is_dir():
        return []
    found = [out / n for n in REPORT_FILES if (out / n).exists()]
    found += sorted(out.glob(REPORT_FIGURES))
    if found and not force:
        raise UsageError(
            f"--out {str(out)!r} already holds an evaluation report ({found[0].name}); "
            "pass --force to replace it, or choose another --out"
        )
    return found


def _evaluate(
    args: argparse.Namespace, agents: dict[str, Any], missions: dict[str, Any],
    settings: list[Any], episodes: int, base: Any, notes: list[str],
    agent_missions: dict[str, list[str]], agent_settings: dict[str, list[str]],
) -> Any:  # fmt: skip
    from baselines.evaluation import evaluate

    print(
        f"evaluating {list(agents)} on {len(missions)} missions x {len(settings)} settings x "
        f"{episodes} episodes (dt = {base.dt}, seed {args.seed})"
        + ("; " + " ".join(notes) if notes else "")
    )
    return evaluate(
        agents, missions, settings, episodes, args.seed, base_config=base,
        progress=not args.quiet, fixed_current="oracle" in agents,
        agent_missions=agent_missions, agent_settings=agent_settings,
        torch_threads=None,  # --torch-threads set them
    )  # fmt: skip


def cmd_evaluate(args: argparse.Namespace) -> None:
    from auv_gym.config import AUVConfig
    from auv_gym.fields import UncertaintyField
    from baselines.evaluation import write_report

    t0 = time.perf_counter()
    args = full_defaults(args)
    settings = benchmark_settings(args.settings)
    base = AUVConfig() if args.dt is None else AUVConfig(dt=args.dt)
    out = check_out_dir(args.out)
    existing_report(out, args.force)
    missions = missions_from_args(args)
    paths = agent_paths(args.agents, args.models_dir)
    episodes = args.episodes or (FULL_EPISODES if args.all_legs else DEFAULT_EPISODES)
    notes: list[str] = []
    agent_missions: dict[str, list[str]] = {}
    agent_settings: dict[str, list[str]] = {}
    options = oracle_options(args)
    if "oracle" in paths:
        missions, agent_missions, agent_settings, note = oracle_share(args, missions, settings)
        notes += [oracle_note(options), note]
        if args.oracle_missions_only and agent_missions:
            missions = {m: missions[m] for m in agent_missions["oracle"]}
            agent_missions = {}
            notes.append("Only the oracle's missions were evaluated (--oracle-missions-only).")
    set_torch_threads(args.torch_threads)
    agents = build_agents(paths, options)
    with claim(out / "summary.json", f"--out {str(out)!r}"):  # two runs never share a folder
        existing_report(out, args.force)  # again: a run that just ended may have written one
        ev = _evaluate(args, agents, missions, settings, episodes, base, notes,
                       agent_missions, agent_settings)  # fmt: skip
        extra = {"command": shlex.join(["auv-gym", *args.argv]),
                 "models": model_records(paths), "notes": notes,
                 "wall_time_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
        # --force: staged, then swapped in; the old report goes once the new one is complete
        write_report(ev, out, figures=not args.no_figures,
                     background=UncertaintyField.default(), extra=extra)  # fmt: skip
    print(f"total {time.perf_counter() - t0:.0f} s")
