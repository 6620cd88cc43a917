"""``auv-gym``: the benchmark's console script (thin; the work is in the library).

auv-gym evaluate                 # shipped PPO models vs HJB, Fig. 6 settings -> reports/evaluation/
auv-gym plan --count 3           # SA-planned missions -> runs/missions/
auv-gym solve --sigma 0.25       # solve (and cache) the HJB feedback
auv-gym train --setting paper    # train PPO (see scripts/train.py)
auv-gym figures reports/evaluation   # re-draw Fig. 6 and the cost distributions
auv-gym demo                     # one episode of each agent on one mission, as a PNG

Errors. A mistake in the command line, or in a file it names, is reported argparse style:
one line ``auv-gym <command>: error: <message>`` on stderr and exit status 2. The
exceptions that count as such user errors are :data:`USER_ERRORS`: :class:`UsageError`
(raised here), ``ValueError`` (the library's convention for bad input: a field out of
range, a damaged file, an unknown name), and the ``OSError`` kinds that name a path
(``FileNotFoundError``, ``FileExistsError``, ``IsADirectoryError``, ``NotADirectoryError``,
``PermissionError``). Every other exception is a bug and keeps its traceback; so does a
user error when the environment variable ``AUV_GYM_DEBUG`` is set.

Nothing shipped in the package (``baselines/missions``, ``baselines/models``) is written
without an explicit flag (``plan --force``, ``train --ship``), and an existing output file
of ``plan`` or an existing training run is not overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: Defaults of ``auv-gym evaluate`` (the README's main command).
DEFAULT_EPISODES = 16
DEFAULT_RANDOM_MISSIONS = 2
DEFAULT_REPORT_DIR = "reports/evaluation"
DEFAULT_AGENTS = "HJB,PPO-paper,PPO-extended"
#: Where ``auv-gym plan`` writes by default (a user folder, not the shipped missions).
DEFAULT_PLAN_DIR = "runs/missions"
#: The installed package folder: shipped data lives under it.
PACKAGE_DIR = Path(__file__).resolve().parent
#: The shipped hyperparameter file (the default of ``auv-gym train --hyperparams``).
HYPERPARAMS_FILE = PACKAGE_DIR / "hyperparams" / "ppo.yml"


class UsageError(Exception):
    """A mistake in the command line or in a file it names (one line, exit status 2)."""


#: Exceptions that mean "the user's input is wrong", reported in one line with exit 2.
USER_ERRORS: tuple[type[BaseException], ...] = (
    UsageError,
    ValueError,
    FileNotFoundError,
    FileExistsError,
    IsADirectoryError,
    NotADirectoryError,
    PermissionError,
)


# ------------------------------------------------------------------ argument types
def _int_at_least(lo: int, kind: str) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}; got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}; got {text!r}")
        return value

    parse.__name__ = kind
    return parse


def _float_above(lo: float, strict: bool, kind: str) -> Any:
    bound = f"> {lo:g}" if strict else f">= {lo:g}"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number {bound}; got {text!r}") from None
        if not math.isfinite(value) or value < lo or (strict and value == lo):
            raise argparse.ArgumentTypeError(f"must be a finite number {bound}; got {text!r}")
        return value

    parse.__name__ = kind
    return parse


#: ``type=`` functions for argparse: an integer >= 1, >= 0; a finite float > 0, >= 0.
positive_int = _int_at_least(1, "positive_int")
nonneg_int = _int_at_least(0, "nonneg_int")
positive_float = _float_above(0.0, True, "positive_float")
nonneg_float = _float_above(0.0, False, "nonneg_float")


class LazyChoices(Sequence[str]):
    """``module.name`` (a tuple of names) as argparse ``choices``, imported on first use,
    so that building the parser imports no library module."""

    def __init__(self, module: str, name: str) -> None:
        self._where = (module, name)
        self._items: tuple[str, ...] | None = None

    def _load(self) -> tuple[str, ...]:
        if self._items is None:
            import importlib

            self._items = tuple(getattr(importlib.import_module(self._where[0]), self._where[1]))
        return self._items

    def __getitem__(self, index: Any) -> Any:
        return self._load()[index]

    def __len__(self) -> int:
        return len(self._load())


def _first_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_out_dir(path: str | os.PathLike[str], flag: str = "--out") -> Path:
    """``path`` as an output folder: an existing folder, or one that can be created."""
    p = Path(path)
    if str(path) == "":
        raise UsageError(f"{flag} must name a folder; got ''")
    base = _first_existing(p)
    if not base.is_dir():
        raise UsageError(f"{flag} {str(path)!r}: {base} exists and is not a folder")
    if not os.access(base, os.W_OK):
        raise UsageError(f"{flag} {str(path)!r}: {base} is not writable")
    return p


def check_out_file(path: str | os.PathLike[str], suffix: str, flag: str = "--out") -> Path:
    """``path`` as an output file with ``suffix``: not a folder, its folder creatable."""
    p = Path(path)
    if p.suffix.lower() != suffix:
        raise UsageError(f"{flag} must be a {suffix} file; got {str(path)!r}")
    if p.is_dir():
        raise UsageError(f"{flag} {str(path)!r} is a folder; give a {suffix} file name")
    check_out_dir(p.parent, flag)
    return p


def in_package(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` lies in the installed package folder (shipped data)."""
    return Path(path).resolve().is_relative_to(PACKAGE_DIR)


# ------------------------------------------------------------------ shared pieces
def _settings(names: str) -> list[Any]:
    from baselines.evaluate import FIG6_SETTINGS

    by_name = {s.name: s for s in FIG6_SETTINGS}
    by_name.update({s.name.split("_")[0]: s for s in FIG6_SETTINGS})  # "a", "b", "c"
    wanted = [x.strip() for x in names.split(",") if x.strip()]
    if not wanted:
        raise UsageError(f"--settings must name at least one of {sorted(by_name)}; got {names!r}")
    out = []
    for n in wanted:
        if n not in by_name:
            raise UsageError(f"--settings: unknown setting {n!r}; allowed: {sorted(by_name)}")
        if by_name[n] in out:
            raise UsageError(f"--settings: {by_name[n].name} given twice in {names!r}")
        out.append(by_name[n])
    return out


def _agent_paths(names: str, models_dir: str | None) -> dict[str, Path | None]:
    """Agent name -> model file (``None`` for HJB), every file checked to exist."""
    from baselines.train import SETTINGS

    models = Path(models_dir) if models_dir is not None else PACKAGE_DIR / "models"
    wanted = [x.strip() for x in names.split(",") if x.strip()]
    if not wanted:
        raise UsageError(f"--agents must name at least one agent; got {names!r}")
    out: dict[str, Path | None] = {}
    for n in wanted:
        setting = n.removeprefix("PPO-").removeprefix("ppo-")
        if n.upper() == "HJB":
            name, path = "HJB", None
        elif setting in SETTINGS:
            name, path = f"PPO-{setting}", models / f"ppo_{setting}.zip"
        elif n.endswith(".zip"):
            name, path = Path(n).stem, Path(n)
        else:
            raise UsageError(
                f"--agents: {n!r} is not HJB, PPO-<setting> ({', '.join(SETTINGS)}) or a .zip"
            )
        if path is not None and not path.is_file():
            raise UsageError(f"--agents: {n}: no model file at {path}")
        if name in out:
            raise UsageError(f"--agents: {name} given twice in {names!r}")
        out[name] = path
    return out


def _agents(paths: dict[str, Path | None]) -> dict[str, Any]:
    from baselines.evaluate import Agent

    agents = {}
    for name, path in paths.items():
        if path is None:
            agents[name] = Agent.hjb()
            continue
        try:
            agents[name] = Agent.ppo(name, path)
        except (ValueError, OSError, EOFError, KeyError) as exc:  # a damaged zip
            raise UsageError(f"--agents: cannot load {path}: {exc}") from exc
    return agents


def _missions(args: argparse.Namespace) -> dict[str, Any]:
    from baselines.evaluate import MANIFEST, MISSIONS_DIR, random_missions, shipped_missions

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


def _torch_threads(n: int) -> None:
    """Small MLP forward passes are fastest on one thread (and the machine is shared)."""
    import torch

    torch.set_num_threads(max(1, n))


def _base_config(dt: float | None) -> Any:
    from auv_gym.config import AUVConfig

    return AUVConfig() if dt is None else AUVConfig(dt=dt)


# ------------------------------------------------------------------ commands
def cmd_evaluate(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import evaluate, write_report

    t0 = time.perf_counter()
    settings = _settings(args.settings)
    base = _base_config(args.dt)
    out = check_out_dir(args.out)
    missions = _missions(args)
    paths = _agent_paths(args.agents, args.models_dir)
    _torch_threads(args.torch_threads)
    agents = _agents(paths)
    print(
        f"evaluating {list(agents)} on {len(missions)} missions x {len(settings)} settings x "
        f"{args.episodes} episodes (dt = {base.dt}, seed {args.seed})"
    )
    ev = evaluate(agents, missions, settings, args.episodes, args.seed, base_config=base)
    extra = {"command": shlex.join(["auv-gym", *args.argv]), "models": _model_records(paths)}
    write_report(
        ev, out, figures=not args.no_figures, background=UncertaintyField.default(), extra=extra
    )
    print(f"total {time.perf_counter() - t0:.0f} s")


def _model_records(paths: dict[str, Path | None]) -> dict[str, Any]:
    import json

    out = {}
    for name, path in paths.items():
        sidecar = None if path is None else path.with_suffix(".json")
        if sidecar is not None and sidecar.is_file():
            out[name] = json.loads(sidecar.read_text(encoding="utf-8"))
    return out


def _plan_manifest(out: Path, entry: dict[str, Any], made: list[dict[str, Any]]) -> dict[str, Any]:
    """The folder's manifest with ``made`` added: earlier entries of other missions are kept
    (each with the parameters it was made with), entries of replaced missions dropped."""
    import json

    from baselines.evaluate import MANIFEST

    path = out / MANIFEST
    if not path.is_file():
        return {**entry, "missions": made}
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
        old_missions = list(old["missions"])
    except (ValueError, KeyError, TypeError) as exc:
        raise UsageError(f"{path} is not a manifest written by auv-gym plan: {exc}") from exc
    params = {k: v for k, v in old.items() if k != "missions"}
    new = {m["name"] for m in made}
    kept = [{**params, **m} for m in old_missions
            if isinstance(m, dict) and m.get("name") not in new]  # fmt: skip
    return {**entry, "missions": kept + made}


def cmd_plan(args: argparse.Namespace) -> None:
    import dataclasses

    from auv_gym.fields import UncertaintyField
    from auv_gym.io import write_json_atomic
    from auv_gym.planning import plan_waypoints
    from baselines.evaluate import MANIFEST

    out = check_out_dir(args.out)
    if in_package(out) and not args.force:
        raise UsageError(f"--out {out} is shipped package data; pass --force to write into it")
    names = [f"sa_{args.method}_s{args.seed + k}" for k in range(args.count)]
    clash = [f"{n}.json" for n in names if (out / f"{n}.json").exists()]
    if clash and not args.force:
        raise UsageError(f"{out} already holds {', '.join(clash)}; pass --force to replace")
    field = UncertaintyField.default()
    entry = {"command": shlex.join(["auv-gym", *args.argv]), "method": args.method,
             "n": args.n, "d_r": args.d_r, "v_r": args.v_r}  # fmt: skip
    made = []
    for k, name in enumerate(names):
        seed = args.seed + k
        t0 = time.perf_counter()
        m = plan_waypoints(
            field, n=args.n, d_r=args.d_r, v_r=args.v_r, seed=seed, method=args.method,
            progress=True,
        )  # fmt: skip
        if not args.keep_history:  # the annealing record is ~150 kB per mission
            levels = 0 if m.history is None else len(m.history)
            m = dataclasses.replace(m, history=None, info={**m.info, "history_levels": levels})
        m.to_json(out / f"{name}.json")
        dt = time.perf_counter() - t0
        made.append({"name": name, "seed": seed, "seconds": round(dt, 1),
                     "total_reduction": m.total_reduction})  # fmt: skip
        print(f"{name}: R_tot = {m.total_reduction:.4g} in {dt:.0f} s -> {out / name}.json")
    write_json_atomic(out / MANIFEST, _plan_manifest(out, entry, made))


def cmd_solve(args: argparse.Namespace) -> None:
    from auv_gym.config import AUVConfig
    from auv_gym.hjb import HJBConfig, HJBSolution
    from auv_gym.hjb.cache import cache_path, load_or_solve

    grid = {k: getattr(args, k) for k in ("n_r", "n_phi", "n_controls") if getattr(args, k)}
    cfg = HJBConfig.from_env_config(AUVConfig(sigma=args.sigma), **grid)
    path = cache_path(cfg)
    t0 = time.perf_counter()
    sol = load_or_solve(cfg, method=args.method, progress=True)
    try:
        HJBSolution.load(path, config=cfg)
        where = f"cached at {path}"
    except (FileNotFoundError, ValueError):
        where = f"NOT cached (could not write {path})"
    print(
        f"HJB sigma = {cfg.sigma}: {sol.method}, {sol.iterations} iterations, residual "
        f"{sol.residual:.2e}, solved in {sol.wall_time:.1f} s (this call "
        f"{time.perf_counter() - t0:.1f} s); {where}"
    )


def cmd_train(args: argparse.Namespace) -> None:
    import dataclasses

    from baselines.train import TrainArgs, train

    names = {f.name for f in dataclasses.fields(TrainArgs)}
    targs = TrainArgs(**{k: v for k, v in vars(args).items() if k in names})
    check_out_dir(targs.runs_dir, "--runs-dir")
    print(f"run {targs.name}: {dataclasses.asdict(targs)}")
    result = train(targs, command=shlex.join(["auv-gym", *args.argv]))
    print(
        f"done: {result.total_timesteps} steps in {result.wall_time:.0f} s -> {result.model_path}"
        f" (last eval mean return {result.record['last_eval_mean_return']})"
    )


def cmd_figures(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import cost_figure, fig6, load_evaluation

    out = Path(args.report)
    for name in ("summary.json", "episodes.csv", "trajectories.npz"):
        if not (out / name).is_file():
            raise UsageError(
                f"no report in {str(out)!r} ({name} missing); write one with "
                f"auv-gym evaluate --out {shlex.quote(str(out))}"
            )
    ev = load_evaluation(out)
    for m in ev.missions:
        fig6(ev, m, out / f"fig6_{m}.png", background=UncertaintyField.default())
    cost_figure(ev, out / "costs.png")
    print(f"figures written to {out}/")


def cmd_demo(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import evaluate, fig6

    settings = _settings(args.settings)
    base = _base_config(args.dt)
    out = check_out_file(args.out, ".png")
    missions = _missions(args)
    name = args.mission or next(iter(missions))
    if name not in missions:
        raise UsageError(f"--mission: unknown mission {name!r}; allowed: {sorted(missions)}")
    paths = _agent_paths(args.agents, args.models_dir)
    _torch_threads(args.torch_threads)
    agents = _agents(paths)
    ev = evaluate(agents, {name: missions[name]}, settings, 1, args.seed, base_config=base)
    fig6(ev, name, out, background=UncertaintyField.default())
    for r in ev.episodes:
        print(f"{r.setting:>14} {r.agent:>13}: cost {r.cost:7.3f}, time {r.mission_time:7.2f}, "
              f"reached {r.waypoints_reached}/{r.n_targets}")  # fmt: skip
    print(f"figure written to {out}")


# ------------------------------------------------------------------ parsers
class ArgumentParser(argparse.ArgumentParser):
    """argparse with a one-line error (``<prog>: error: <message>``, exit status 2)."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# fmt: off
def _add_mission_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--missions-dir", default=None,
                   help="folder of SA-planned mission JSON files (default: baselines/missions)")
    p.add_argument("--max-sa", type=nonneg_int, default=None,
                   help="use at most this many SA missions of --missions-dir (default: all)")
    p.add_argument("--random", type=nonneg_int, default=DEFAULT_RANDOM_MISSIONS,
                   help="random feasible missions between the default endpoints to add")
    p.add_argument("--mission-seed", type=nonneg_int, default=0,
                   help="seed of the random missions")
    p.add_argument("--agents", default=DEFAULT_AGENTS,
                   help="comma-separated: HJB, PPO-paper, PPO-extended or model .zip paths")
    p.add_argument("--models-dir", default=None, help="shipped models (default baselines/models)")
    p.add_argument("--settings", default="a,b,c",
                   help="Fig. 6 settings: a (no currents), b (GP currents), c (sigma 0.25)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="seed of the episodes (CRN)")
    p.add_argument("--dt", type=positive_float, default=None,
                   help="control step (default: the env's)")
    p.add_argument("--torch-threads", type=positive_int, default=1, help="torch threads for PPO")


def add_train_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``auv-gym train`` / ``scripts/train.py`` (the fields of
    :class:`baselines.training.TrainArgs`, with the same defaults)."""
    flag = argparse.BooleanOptionalAction
    p.add_argument("--setting", default="paper",
                   help="observation setting: an entry of the YAML file (default: paper)")
    p.add_argument("--hyperparams", default=str(HYPERPARAMS_FILE),
                   help="hyperparameter YAML file (default: the shipped ppo.yml)")
    p.add_argument("--seed", type=nonneg_int, default=0,
                   help="seed of PPO and of sub-environment i (seed + i)")
    p.add_argument("--total-timesteps", type=nonneg_int, default=0,
                   help="env steps to train; 0 = the YAML's n_timesteps")
    p.add_argument("--run-name", default="",
                   help="folder under runs-dir; '' = ppo-<setting>-s<seed>")
    p.add_argument("--runs-dir", default="runs", help="root folder of the runs (default: runs)")
    p.add_argument("--resume", default="", help="checkpoint .zip to continue from")
    p.add_argument("--force", action="store_true",
                   help="clear an existing run folder of the same name first")
    p.add_argument("--checkpoint-freq", type=nonneg_int, default=100_000,
                   help="env steps between checkpoints (0 = none)")
    p.add_argument("--eval-freq", type=nonneg_int, default=100_000,
                   help="env steps between evaluations at the default dt (0 = none)")
    p.add_argument("--n-eval-episodes", type=positive_int, default=64,
                   help="episodes per evaluation (= eval-envs: one each, CRN)")
    p.add_argument("--eval-envs", type=positive_int, default=64,
                   help="sub-environments of the evaluation env")
    p.add_argument("--progress-bar", action=flag, default=True, help="SB3's progress bar")
    p.add_argument("--tensorboard", action=flag, default=True,
                   help="write TensorBoard logs to <run>/tb")
    p.add_argument("--torch-threads", type=positive_int, default=1,
                   help="torch intra-op threads (1 is fastest for small MLPs)")
    p.add_argument("--ship", action=flag, default=False,
                   help="copy the model to baselines/models/ppo_<setting>.zip")
    p.add_argument("--ship-best", action=flag, default=False,
                   help="ship this run's best evaluated model instead of the final one")
    p.add_argument("--models-dir", default="",
                   help="where --ship writes (default: the shipped baselines/models)")


def build_parser() -> argparse.ArgumentParser:
    """The ``auv-gym`` parser with its six subcommands (it imports no library module)."""
    parser = ArgumentParser(
        prog="auv-gym", description="AUVWaypoint-v0 benchmark: PPO vs the paper's HJB feedback"
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("evaluate", help="benchmark the agents (the README's main command)")
    _add_mission_args(p)
    p.add_argument("--episodes", type=positive_int, default=DEFAULT_EPISODES,
                   help="episodes per mission")
    p.add_argument("--out", default=DEFAULT_REPORT_DIR, help="report folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("plan", help="plan SA missions on the default field")
    p.add_argument("--count", type=positive_int, default=3,
                   help="missions (seeds seed .. seed+count-1)")
    p.add_argument("--seed", type=nonneg_int, default=0)
    p.add_argument("--method", default="paper", metavar="METHOD",
                   choices=LazyChoices("auv_gym.planning", "METHODS"),
                   help="the planner: %(choices)s (default: paper)")
    p.add_argument("--n", type=positive_int, default=15, help="waypoints N (paper: 15)")
    p.add_argument("--d-r", type=positive_float, default=0.3, help="D_R (paper: 0.3)")
    p.add_argument("--v-r", type=positive_float, default=2.0, help="V_R (paper: 2)")
    p.add_argument("--out", default=DEFAULT_PLAN_DIR,
                   help=f"mission folder (default: {DEFAULT_PLAN_DIR}; the shipped "
                   "baselines/missions needs --force)")
    p.add_argument("--force", action="store_true",
                   help="replace existing missions of the same name / write shipped data")
    p.add_argument("--keep-history", action="store_true", help="store the annealing record")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("solve", help="solve and cache the HJB feedback")
    p.add_argument("--sigma", type=positive_float, default=0.05,
                   help="noise intensity (paper: 0.05, 0.25)")
    p.add_argument("--method", default="policy_iteration", metavar="METHOD",
                   choices=LazyChoices("auv_gym.hjb", "METHODS"),
                   help="the solver: %(choices)s (default: policy_iteration)")
    p.add_argument("--n-r", type=nonneg_int, default=0, help="r intervals (0: default)")
    p.add_argument("--n-phi", type=nonneg_int, default=0, help="phi nodes (0: default)")
    p.add_argument("--n-controls", type=nonneg_int, default=0, help="controls (0: default)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("train", help="train PPO (see scripts/train.py)")
    add_train_arguments(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("figures", help="re-draw Fig. 6 and the cost plot of a report folder")
    p.add_argument("report", nargs="?", default=DEFAULT_REPORT_DIR)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("demo", help="one episode per agent on one mission, drawn as Fig. 6")
    _add_mission_args(p)
    p.add_argument("--mission", default="", help="mission name (default: the first)")
    p.add_argument("--out", default="reports/demo.png", help="the PNG file")
    p.set_defaults(func=cmd_demo)
    return parser
# fmt: on


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> None:
    """Run one subcommand; a user error (:data:`USER_ERRORS`) exits 2 with one line."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        args.func(args)
    except USER_ERRORS as exc:
        if os.environ.get("AUV_GYM_DEBUG"):
            raise
        parser.exit(2, f"auv-gym {args.command}: error: {_one_line(exc)}\n")


if __name__ == "__main__":
    main()
