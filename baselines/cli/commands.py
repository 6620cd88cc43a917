"""The ``auv-gym`` subcommands: each checks its arguments, then calls the library."""

from __future__ import annotations

import argparse
import shlex
import time
from pathlib import Path
from typing import Any

from baselines.cli.args import (
    UsageError,
    check_new_file,
    check_out_dir,
    claim_new_file,
    in_package,
    set_torch_threads,
)
from baselines.cli.evaluate import agent_paths, benchmark_settings, build_agents, missions_from_args


# ------------------------------------------------------------------ shared pieces
def _base_config(dt: float | None) -> Any:
    from auv_gym.config import AUVConfig

    return AUVConfig() if dt is None else AUVConfig(dt=dt)


# ------------------------------------------------------------------ commands
def _old_manifest(out: Path) -> tuple[dict[str, Any], list[Any]]:
    """The parameters and mission entries of ``out``'s existing manifest (none: empty);
    read before anything is written, so that a damaged manifest stops ``plan`` at once."""
    import json

    from auv_gym.files import read_text
    from baselines.evaluation import MANIFEST

    path = out / MANIFEST
    if not path.exists():
        return {}, []
    try:
        old = json.loads(read_text(path))
        old_missions = list(old["missions"])
        params = {k: v for k, v in old.items() if k != "missions"}
    except (ValueError, KeyError, TypeError, AttributeError, OSError) as exc:
        raise UsageError(f"{path} is not a manifest written by auv-gym plan: {exc}") from exc
    return params, old_missions


def _plan_manifest(
    old: tuple[dict[str, Any], list[Any]], entry: dict[str, Any], made: list[dict[str, Any]]
) -> dict[str, Any]:
    """The folder's manifest with ``made`` added: earlier entries of other missions are kept
    (each with the parameters it was made with), entries of replaced missions dropped."""
    params, old_missions = old
    new = {m["name"] for m in made}
    kept = [{**params, **m} for m in old_missions
            if isinstance(m, dict) and m.get("name") not in new]  # fmt: skip
    return {**entry, "missions": kept + made}


def _plan_names(args: argparse.Namespace, out: Path) -> list[str]:
    """The missions' names; none of them may exist already without ``--force``."""
    names = [f"sa_{args.method}_s{args.seed + k}" for k in range(args.count)]
    clash = [f"{n}.json" for n in names if (out / f"{n}.json").exists()]
    if clash and not args.force:
        raise UsageError(f"{out} already holds {', '.join(clash)}; pass --force to replace")
    odd = [f"{n}.json" for n in names if (out / f"{n}.json").is_dir()]
    if odd:
        raise UsageError(f"{out}: {', '.join(odd)} exists and is a folder, not a mission file")
    return names


def _save_mission(
    args: argparse.Namespace, out: Path, name: str, mission: Any, made: dict[str, Any]
) -> None:
    """Write one mission and add it to the folder's manifest, both under the manifest's
    lock (the manifest read, changed and written there), so that concurrent ``plan``
    calls into one folder neither replace each other's missions nor lose entries."""
    from auv_gym.files import exclusive_lock
    from auv_gym.io import write_json_atomic
    from baselines.evaluation import MANIFEST

    with exclusive_lock(out / MANIFEST):
        if (out / f"{name}.json").exists() and not args.force:  # written since the check
            raise UsageError(f"{out} already holds {name}.json; pass --force to replace")
        old = _old_manifest(out)
        mission.to_json(out / f"{name}.json")
        entry = {"command": shlex.join(["auv-gym", *args.argv]), "method": args.method,
                 "n": args.n, "d_r": args.d_r, "v_r": args.v_r}  # fmt: skip
        write_json_atomic(out / MANIFEST, _plan_manifest(old, entry, [made]))


def cmd_plan(args: argparse.Namespace) -> None:
    import dataclasses

    from auv_gym.fields import UncertaintyField
    from auv_gym.planning import plan_waypoints

    out = check_out_dir(args.out, shipped_ok=True)
    if in_package(out) and not args.force:
        raise UsageError(f"--out {out} is shipped package data; pass --force to write into it")
    names = _plan_names(args, out)
    _old_manifest(out)  # checked before anything is written
    field = UncertaintyField.default()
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
        dt = time.perf_counter() - t0
        made = {"name": name, "seed": seed, "seconds": round(dt, 1),
                "total_reduction": m.total_reduction}  # fmt: skip
        _save_mission(args, out, name, m, made)
        print(f"{name}: R_tot = {m.total_reduction:.4g} in {dt:.0f} s -> {out / name}.json")


def cmd_solve(args: argparse.Namespace) -> None:
    from auv_gym.config import AUVConfig
    from auv_gym.hjb import HJBConfig, HJBSolution
    from auv_gym.hjb.relative.cache import cache_path, load_or_solve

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


def train_args(args: argparse.Namespace) -> Any:
    """The :class:`~baselines.training.args.TrainArgs` of ``auv-gym train`` 's arguments."""
    import dataclasses

    from baselines.training.args import TrainArgs

    names = {f.name for f in dataclasses.fields(TrainArgs)}
    return TrainArgs(**{k: v for k, v in vars(args).items() if k in names})


def cmd_train(args: argparse.Namespace) -> None:
    import dataclasses

    check_out_dir(args.runs_dir, "--runs-dir")
    if args.ship and args.models_dir:  # every output folder checked before the run starts
        check_out_dir(args.models_dir, "--models-dir", shipped_ok=True)
    targs = train_args(args)  # checked before torch is imported
    from baselines.training import train  # a missing extra: an error naming it

    print(f"run {targs.name}: {dataclasses.asdict(targs)}")
    result = train(targs, command=shlex.join(["auv-gym", *args.argv]))
    print(
        f"done: {result.total_timesteps} steps in {result.wall_time:.0f} s -> {result.model_path}"
        f" (last eval mean return {result.record['last_eval_mean_return']})"
    )


def cmd_figures(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluation import cost_figure, fig6, load_evaluation

    out = Path(args.report)
    for name in ("summary.json", "episodes.csv", "trajectories.npz"):
        if not (out / name).exists():  # a FIFO or a folder: load_evaluation names it
            raise UsageError(
                f"no report in {str(out)!r} ({name} missing); write one with "
                f"auv-gym evaluate --out {shlex.quote(str(out))}"
            )
    try:
        ev = load_evaluation(out)
    except (ValueError, OSError) as exc:
        raise UsageError(f"{out} is not a readable report of auv-gym evaluate: {exc}") from exc
    if not ev.episodes:
        raise UsageError(f"no episodes in {out / 'episodes.csv'}")
    for m in ev.missions:
        fig6(ev, m, out / f"fig6_{m}.png", background=UncertaintyField.default())
    cost_figure(ev, out / "costs.png")
    print(f"figures written to {out}/")


def cmd_demo(args: argparse.Namespace) -> None:
    from auv_gym.fields import UncertaintyField
    from baselines.evaluation import evaluate, fig6

    settings = benchmark_settings(args.settings)
    base = _base_config(args.dt)
    check_new_file(args.out, args.force, ".png")  # at once; again under the lock below
    missions = missions_from_args(args)
    name = args.mission or next(iter(missions))
    if name not in missions:
        raise UsageError(f"--mission: unknown mission {name!r}; allowed: {sorted(missions)}")
    paths = agent_paths(args.agents, args.models_dir)
    set_torch_threads(args.torch_threads)
    agents = build_agents(paths, {})
    with claim_new_file(args.out, args.force, ".png") as out:  # held through the write
        ev = evaluate(agents, {name: missions[name]}, settings, 1, args.seed, base_config=base,
                      torch_threads=None)  # --torch-threads set them  # fmt: skip
        fig6(ev, name, out, background=UncertaintyField.default())
    for r in ev.episodes:
        print(f"{r.setting:>14} {r.agent:>13}: cost {r.cost:7.3f}, time {r.mission_time:7.2f}, "
              f"reached {r.waypoints_reached}/{r.n_targets}")  # fmt: skip
    print(f"figure written to {out}")
