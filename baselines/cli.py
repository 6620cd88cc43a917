"""``auv-gym``: the benchmark's console script (thin; the work is in the library).

auv-gym evaluate                 # shipped PPO models vs HJB, Fig. 6 settings -> reports/evaluation/
auv-gym plan --count 3           # SA-planned missions -> baselines/missions/
auv-gym solve --sigma 0.25       # solve (and cache) the HJB feedback
auv-gym train --setting paper    # train PPO (see scripts/train.py)
auv-gym figures reports/evaluation   # re-draw Fig. 6 and the cost distributions
auv-gym demo                     # one episode of each agent on one mission, as a PNG
"""

from __future__ import annotations

import argparse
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


def _settings(names: str) -> list[Any]:
    from baselines.evaluate import FIG6_SETTINGS

    by_name = {s.name: s for s in FIG6_SETTINGS}
    by_name.update({s.name.split("_")[0]: s for s in FIG6_SETTINGS})  # "a", "b", "c"
    out = []
    for n in filter(None, (x.strip() for x in names.split(","))):
        if n not in by_name:
            raise SystemExit(f"--settings: unknown setting {n!r}; allowed: {sorted(by_name)}")
        out.append(by_name[n])
    return out


def _agents(names: str, models_dir: str | None) -> dict[str, Any]:
    from baselines.evaluate import Agent
    from baselines.train import SETTINGS, shipped_model_path

    agents: dict[str, Any] = {}
    for n in filter(None, (x.strip() for x in names.split(","))):
        if n.upper() == "HJB":
            agents["HJB"] = Agent.hjb()
            continue
        setting = n.removeprefix("PPO-").removeprefix("ppo-")
        if setting in SETTINGS:
            path = shipped_model_path(setting, models_dir)
            if not path.is_file():
                print(f"auv-gym: skipping {n}: no model at {path}", file=sys.stderr)
                continue
            agents[f"PPO-{setting}"] = Agent.ppo(f"PPO-{setting}", path)
        elif n.endswith(".zip") and Path(n).is_file():
            agents[Path(n).stem] = Agent.ppo(Path(n).stem, n)
        else:
            raise SystemExit(
                f"--agents: {n!r} is not HJB, PPO-<setting> ({', '.join(SETTINGS)}) or a .zip"
            )
    return agents


def _missions(args: argparse.Namespace) -> dict[str, Any]:
    from baselines.evaluate import random_missions, shipped_missions

    missions: dict[str, Any] = dict(shipped_missions(args.missions_dir))
    if args.max_sa is not None:
        if args.max_sa < 0:
            raise ValueError(f"--max-sa must be >= 0 (0 = no SA missions); got {args.max_sa}")
        missions = dict(list(missions.items())[: args.max_sa])
    missions.update(random_missions(args.random, args.mission_seed))
    if not missions:
        raise SystemExit("no missions: ship some with `auv-gym plan` or pass --random N")
    return missions


def cmd_evaluate(args: argparse.Namespace) -> None:
    from auv_gym.config import AUVConfig
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import evaluate, write_report

    t0 = time.perf_counter()
    _torch_threads(args.torch_threads)
    agents = _agents(args.agents, args.models_dir)
    missions = _missions(args)
    settings = _settings(args.settings)
    base = AUVConfig() if args.dt is None else AUVConfig(dt=args.dt)
    print(
        f"evaluating {list(agents)} on {len(missions)} missions x {len(settings)} settings x "
        f"{args.episodes} episodes (dt = {base.dt}, seed {args.seed})"
    )
    ev = evaluate(agents, missions, settings, args.episodes, args.seed, base_config=base)
    extra = {"command": shlex.join(["auv-gym", *args.argv]), "models": _model_records(args)}
    write_report(
        ev, args.out, figures=not args.no_figures, background=UncertaintyField.default(),
        extra=extra,
    )  # fmt: skip
    print(f"total {time.perf_counter() - t0:.0f} s")


def _torch_threads(n: int) -> None:
    """Small MLP forward passes are fastest on one thread (and the machine is shared)."""
    import torch

    torch.set_num_threads(max(1, n))


def _model_records(args: argparse.Namespace) -> dict[str, Any]:
    import json

    from baselines.train import SETTINGS, shipped_model_path

    out = {}
    for s in SETTINGS:
        p = shipped_model_path(s, args.models_dir).with_suffix(".json")
        if p.is_file():
            out[f"PPO-{s}"] = json.loads(p.read_text())
    return out


def cmd_plan(args: argparse.Namespace) -> None:
    import dataclasses

    from auv_gym.fields import UncertaintyField
    from auv_gym.io import write_json_atomic
    from auv_gym.planning import plan_waypoints
    from baselines.evaluate import MANIFEST

    field = UncertaintyField.default()
    out = Path(args.out)
    command = shlex.join(["auv-gym", *args.argv])
    made = []
    for k in range(args.count):
        seed = args.seed + k
        t0 = time.perf_counter()
        m = plan_waypoints(
            field, n=args.n, d_r=args.d_r, v_r=args.v_r, seed=seed, method=args.method,
            progress=True,
        )  # fmt: skip
        name = f"sa_{args.method}_s{seed}"
        if not args.keep_history:  # the annealing record is ~150 kB per mission
            levels = 0 if m.history is None else len(m.history)
            m = dataclasses.replace(m, history=None, info={**m.info, "history_levels": levels})
        m.to_json(out / f"{name}.json")
        dt = time.perf_counter() - t0
        made.append({"name": name, "seed": seed, "seconds": round(dt, 1),
                     "total_reduction": m.total_reduction})  # fmt: skip
        print(f"{name}: R_tot = {m.total_reduction:.4g} in {dt:.0f} s -> {out / name}.json")
    write_json_atomic(
        out / MANIFEST,
        {"command": command, "method": args.method, "n": args.n, "d_r": args.d_r,
         "v_r": args.v_r, "missions": made},
    )  # fmt: skip


def cmd_solve(args: argparse.Namespace) -> None:
    from auv_gym.config import AUVConfig
    from auv_gym.hjb import HJBConfig
    from auv_gym.hjb.cache import cache_path, load_or_solve

    grid = {k: getattr(args, k) for k in ("n_r", "n_phi", "n_controls") if getattr(args, k)}
    cfg = HJBConfig.from_env_config(AUVConfig(sigma=args.sigma), **grid)
    t0 = time.perf_counter()
    sol = load_or_solve(cfg, method=args.method, progress=True)
    print(
        f"HJB sigma = {cfg.sigma}: {sol.method}, {sol.iterations} iterations, residual "
        f"{sol.residual:.2e}, solved in {sol.wall_time:.1f} s (this call "
        f"{time.perf_counter() - t0:.1f} s); cached at {cache_path(cfg)}"
    )


def cmd_train(args: argparse.Namespace) -> None:
    import dataclasses

    from baselines.train import TrainArgs, train

    names = {f.name for f in dataclasses.fields(TrainArgs)}
    targs = TrainArgs(**{k: v for k, v in vars(args).items() if k in names})
    result = train(targs, command=shlex.join(["auv-gym", *args.argv]))
    print(
        f"done: {result.total_timesteps} steps in {result.wall_time:.0f} s -> {result.model_path}"
    )


def cmd_figures(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import cost_figure, fig6, load_evaluation

    ev = load_evaluation(args.report)
    out = Path(args.report)
    for m in ev.missions:
        fig6(ev, m, out / f"fig6_{m}.png", background=UncertaintyField.default())
    cost_figure(ev, out / "costs.png")
    print(f"figures written to {out}/")


def cmd_demo(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluate import evaluate, fig6

    _torch_threads(args.torch_threads)
    agents = _agents(args.agents, args.models_dir)
    missions = _missions(args)
    name = args.mission or next(iter(missions))
    if name not in missions:
        raise SystemExit(f"--mission: unknown mission {name!r}; allowed: {sorted(missions)}")
    ev = evaluate(agents, {name: missions[name]}, _settings(args.settings), 1, args.seed)
    fig6(ev, name, Path(args.out), background=UncertaintyField.default())
    for r in ev.episodes:
        print(f"{r.setting:>14} {r.agent:>13}: cost {r.cost:7.3f}, time {r.mission_time:7.2f}, "
              f"reached {r.waypoints_reached}/{r.n_targets}")  # fmt: skip
    print(f"figure written to {args.out}")


def _add_mission_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--missions-dir",
        default=None,
        help="folder of SA-planned mission JSON files (default: baselines/missions)",
    )
    p.add_argument(
        "--max-sa",
        type=int,
        default=None,
        help="use at most this many shipped SA missions (default: all)",
    )
    p.add_argument(
        "--random",
        type=int,
        default=DEFAULT_RANDOM_MISSIONS,
        help="random feasible missions between the default endpoints to add",
    )
    p.add_argument("--mission-seed", type=int, default=0, help="seed of the random missions")
    p.add_argument(
        "--agents",
        default=DEFAULT_AGENTS,
        help="comma-separated: HJB, PPO-paper, PPO-extended or model .zip paths",
    )
    p.add_argument("--models-dir", default=None, help="shipped models (default baselines/models)")
    p.add_argument(
        "--settings",
        default="a,b,c",
        help="Fig. 6 settings: a (no currents), b (GP currents), c (sigma 0.25)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the episodes (CRN)")
    p.add_argument("--torch-threads", type=int, default=1, help="torch threads for PPO")


def build_parser() -> argparse.ArgumentParser:
    from baselines.train import TrainArgs, args_parser

    parser = argparse.ArgumentParser(
        prog="auv-gym", description="AUVWaypoint-v0 benchmark: PPO vs the paper's HJB feedback"
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("evaluate", help="benchmark the agents (the README's main command)")
    _add_mission_args(p)
    p.add_argument("--episodes", type=int, default=DEFAULT_EPISODES, help="episodes per mission")
    p.add_argument("--dt", type=float, default=None, help="control step (default: the env's)")
    p.add_argument("--out", default=DEFAULT_REPORT_DIR, help="report folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("plan", help="plan SA missions on the default field")
    p.add_argument("--count", type=int, default=3, help="missions (seeds seed .. seed+count-1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--method", default="paper", help="paper, adaptive, greedy or random")
    p.add_argument("--n", type=int, default=15, help="waypoints N (paper: 15)")
    p.add_argument("--d-r", type=float, default=0.3, help="D_R (paper: 0.3)")
    p.add_argument("--v-r", type=float, default=2.0, help="V_R (paper: 2)")
    p.add_argument("--out", default=str(Path(__file__).with_name("missions")))
    p.add_argument("--keep-history", action="store_true", help="store the annealing record")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("solve", help="solve and cache the HJB feedback")
    p.add_argument("--sigma", type=float, default=0.05, help="noise intensity (paper: 0.05, 0.25)")
    p.add_argument("--method", default="policy_iteration")
    p.add_argument("--n-r", type=int, default=0, help="r intervals (0: default)")
    p.add_argument("--n-phi", type=int, default=0, help="phi nodes (0: default)")
    p.add_argument("--n-controls", type=int, default=0, help="controls (0: default)")
    p.set_defaults(func=cmd_solve)

    train_parser = args_parser(TrainArgs, "train PPO (see scripts/train.py)")
    p = sub.add_parser("train", help="train PPO", parents=[train_parser], add_help=False)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("figures", help="re-draw Fig. 6 and the cost plot of a report folder")
    p.add_argument("report", nargs="?", default=DEFAULT_REPORT_DIR)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("demo", help="one episode per agent on one mission, drawn as Fig. 6")
    _add_mission_args(p)
    p.add_argument("--mission", default="", help="mission name (default: the first)")
    p.add_argument("--out", default="reports/demo.png")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> None:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    args.func(args)


if __name__ == "__main__":
    main()
