"""Score the learned ``AUVInformative-v0`` agents (issue 19) on the suite's fixed missions.

    python scripts/eval_informative_learned.py [--runs runs/informative] [--episodes 16]
        [--out results/informative/learned] [--force] [--ship]

Every run ``<runs>/<algo>-informative-s<seed>/model.zip`` (trained on random fields,
``results/informative/learned/sweep.yml``) flies the three missions of
``AUVInformative-v0`` at ``T = 80`` (the default coastal mission, random-0, random-1:
``baselines.informative.evaluate.suite_missions``) in the unchanged env at the default
``dt``; episode ``j`` is seeded ``j`` for every agent, the paper's decoupled method and the
paper's method re-flown with its plan from ``results/informative/baselines.json`` (common
noise, as ``scripts/eval_informative.py``). Score per mission:
0 = the paper's method's mean delivered information, 1 = greedy's (the suite's strongest
baseline). Writes ``learned.json`` (everything), ``per_seed.csv``, ``curves.csv`` and
``curves.png`` (learning curves against env steps and wall time). ``--ship``: the PPO seed of
highest mean score to ``baselines/models/informative/ppo_informative.zip`` with its record.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.files import read_bytes
from auv_gym.io import write_atomic, write_json_atomic, write_text_atomic
from baselines.informative.agents import WaypointTracker
from baselines.informative.evaluate import rollout, suite_missions
from baselines.informative.learned import (
    BlockAgent,
    load_curves,
    paired_difference,
    score,
    seed_statistics,
)
from baselines.informative.paths import LegModel

ALGOS = ("ppo", "sac")
SHIP_DIR = Path("baselines/models/informative")


def episodes(rec: dict[str, Any]) -> dict[str, Any]:
    """The per-episode arrays of a rollout as lists, and their summary."""
    keys = ("delivered", "information", "measurements", "time")
    out: dict[str, Any] = {k: [float(x) for x in rec[k]] for k in keys}
    out["reason"] = [str(x) for x in rec["reason"]]
    out["reach_rate"] = float(rec["reached"].mean())
    out["delivered_mean"] = float(rec["delivered"].mean())
    out["measurements_mean"] = float(rec["measurements"].mean())
    out["time_mean"] = float(rec["time"].mean())
    return out


def references(
    missions: list[Any], cfg: InformativeConfig, seeds: list[int], baselines: dict[str, Any]
) -> dict[str, Any]:
    """The paper's decoupled method on every mission, re-flown per episode on the same
    seeds with its plan from ``baselines.json`` (no re-planning), and greedy's mean from
    ``baselines.json`` (the score-1 reference; same seeds 0..15)."""
    from auv_gym.hjb import HJBConfig, load_or_solve

    sol = load_or_solve(HJBConfig.from_env_config(cfg.physics))
    model = LegModel(sol, sol)  # the tracker uses the feedback only (no E[T] table)
    cases = {r["mission"]: r for r in baselines["results"] if r["env_id"] == "AUVInformative-v0"}
    out: dict[str, Any] = {}
    for m in missions:
        case = cases[m.name]
        plan = np.asarray(case["paper_plan"], dtype=np.float64)
        paper = WaypointTracker(model, [plan] * len(seeds), cfg.physics.delta)
        ep = episodes(rollout(m, cfg, paper, seeds))
        ep["baselines_json_mean"] = case["paper"]["delivered_mean"]
        out[m.name] = {"paper": ep, "greedy": {"delivered_mean": case["greedy"]["delivered_mean"],
                       "reach_rate": case["greedy"]["reach_rate"]}}  # fmt: skip
        print(f"reference {m.name}: paper {ep['delivered_mean']:.3f} (baselines.json "
              f"{case['paper']['delivered_mean']:.3f}), greedy "
              f"{case['greedy']['delivered_mean']:.3f}", flush=True)  # fmt: skip
    return out


def load_model(path: Path, algo: str) -> Any:
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[algo].load(str(path), device="cpu")


def evaluate_runs(
    run_dirs: list[tuple[Path, str]], missions: list[Any], cfg: InformativeConfig,
    seeds: list[int], refs: dict[str, Any],
) -> list[dict[str, Any]]:  # fmt: skip
    """Every run's model on every mission (all models in one vector env per mission, block
    ``k`` of ``len(seeds)`` sub-envs model ``k``'s): episodes, score, paired difference to
    the paper's method."""
    import json

    n = len(seeds)
    runs: list[dict[str, Any]] = []
    for run, algo in run_dirs:
        record = json.loads((run / "model.json").read_text(encoding="utf-8"))
        runs.append({"run": run.name, "algo": algo, "seed": int(record["seed"]),
                     "total_timesteps": int(record["total_timesteps"]),
                     "wall_time_s": record["wall_time_s"], "missions": {}})  # fmt: skip
    agent = BlockAgent([load_model(run / "model.zip", algo) for run, algo in run_dirs], n)
    for m in missions:
        rec = rollout(m, cfg, agent, seeds * len(run_dirs))
        paper, greedy = refs[m.name]["paper"], refs[m.name]["greedy"]
        for k, res in enumerate(runs):
            block = {key: v[k * n : (k + 1) * n] for key, v in rec.items()
                     if isinstance(v, np.ndarray) and v.shape[:1] == (n * len(runs),)}  # fmt: skip
            ep = episodes(block)
            ep["score"] = float(score(ep["delivered_mean"], paper["delivered_mean"],
                                      greedy["delivered_mean"]))  # fmt: skip
            ep["minus_paper"] = paired_difference(ep["delivered"], paper["delivered"])
            ep["ratio_to_paper"] = (ep["delivered_mean"] / paper["delivered_mean"]
                                    if paper["delivered_mean"] > 0 else None)  # fmt: skip
            res["missions"][m.name] = ep
        print(f"{m.name}: " + "  ".join(f"{r['run']} {r['missions'][m.name]['delivered_mean']:.2f}"
              f" ({r['missions'][m.name]['reach_rate']:.2f})" for r in runs), flush=True)  # fmt: skip
    for res in runs:
        res["mean_score"] = float(np.mean([v["score"] for v in res["missions"].values()]))
    return runs


def summarise(runs: list[dict[str, Any]], names: list[str]) -> dict[str, Any]:
    """Per algorithm: rliable IQM / mean / median of the scores over seeds x missions, P(X >
    paper), reach rate, information relative to the paper's method."""
    out: dict[str, Any] = {}
    for algo in ALGOS:
        mine = [r for r in runs if r["algo"] == algo]
        if not mine:
            continue
        x = np.array([[r["missions"][n]["score"] for n in names] for r in mine])
        stats = seed_statistics(x, np.zeros((1, len(names))))
        stats["per_mission_mean_score"] = dict(zip(names, x.mean(axis=0).tolist(), strict=True))
        stats["reach_rate"] = float(np.mean([r["missions"][n]["reach_rate"]
                                             for r in mine for n in names]))  # fmt: skip
        stats["reach_rate_per_mission"] = {
            n: float(np.mean([r["missions"][n]["reach_rate"] for r in mine])) for n in names
        }
        stats["ratio_to_paper"] = {
            n: float(np.mean([r["missions"][n]["ratio_to_paper"] for r in mine]))
            for n in names if mine[0]["missions"][n]["ratio_to_paper"] is not None
        }  # fmt: skip
        out[algo] = stats
    return out


def per_seed_csv(runs: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["algo", "seed", "mission", "delivered_mean", "score", "reach_rate",
                "measurements_mean", "time_mean", "minus_paper_mean", "minus_paper_se"])  # fmt: skip
    for r in runs:
        for name, m in r["missions"].items():
            w.writerow([r["algo"], r["seed"], name, f"{m['delivered_mean']:.4f}",
                        f"{m['score']:.4f}", f"{m['reach_rate']:.4f}",
                        f"{m['measurements_mean']:.2f}", f"{m['time_mean']:.2f}",
                        f"{m['minus_paper']['mean']:.4f}", f"{m['minus_paper']['se']:.4f}"])  # fmt: skip
    return buf.getvalue()


def curves(run_dirs: list[tuple[Path, str]]) -> tuple[str, dict[str, Any]]:
    """``curves.csv`` (run, kind, env steps, wall s, return) and the arrays for the figure."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["run", "curve", "env_steps", "wall_s", "return"])
    data: dict[str, Any] = {}
    for run, _ in run_dirs:
        try:
            c = load_curves(run)
        except FileNotFoundError as exc:  # a run trained without --tensorboard
            print(f"no curve: {exc}")
            continue
        data[run.name] = c
        for kind, arr in c.items():
            for s, t, v in arr:
                w.writerow([run.name, kind, int(s), f"{t:.1f}", f"{v:.4f}"])
    return buf.getvalue(), data


def figure(data: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharey="row")
    for name, c in data.items():
        color = "C0" if name.startswith("ppo") else "C3"
        for row, kind in enumerate(("train_return", "eval_return")):
            arr = c[kind]
            if len(arr):
                axes[row, 0].plot(arr[:, 0], arr[:, 2], color=color, alpha=0.7, lw=1)
                axes[row, 1].plot(arr[:, 1] / 60, arr[:, 2], color=color, alpha=0.7, lw=1)
    axes[0, 0].set_ylabel("training return (random fields, dt 0.2)")
    axes[1, 0].set_ylabel("eval delivered info (random fields, dt 0.02)")
    for ax in axes[1]:
        ax.set_xlabel("")
    axes[1, 0].set_xlabel("env steps")
    axes[1, 1].set_xlabel("wall minutes (nice 19, shared 2-core machine)")
    n_ppo = sum(k.startswith("ppo") for k in data)
    fig.suptitle(f"AUVInformative-v0 learned agents (blue PPO x {n_ppo}, "
                 f"red SAC x {len(data) - n_ppo})")  # fmt: skip
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, lambda fh: fh.write(buf.getvalue()))


def ship(runs: list[dict[str, Any]], runs_dir: Path, summary: dict[str, Any]) -> Path:
    """The PPO seed of highest mean suite score, with a record of why."""
    import json

    best = max((r for r in runs if r["algo"] == "ppo"), key=lambda r: r["mean_score"])
    src = runs_dir / best["run"]
    record = json.loads((src / "model.json").read_text(encoding="utf-8"))
    record["env_id"] = "AUVInformative-v0"
    record["selection"] = {
        "why": "highest mean suite score of the 5 PPO seeds (selected on the suite itself: "
               "the claim is the 5-seed IQM in results/informative/learned, not this seed)",
        "mean_score": best["mean_score"],
        "missions": {n: {k: m[k] for k in ("score", "delivered_mean", "reach_rate")}
                     for n, m in best["missions"].items()},
        "ppo_iqm": summary["ppo"]["iqm"],
    }  # fmt: skip
    dest = SHIP_DIR / "ppo_informative.zip"
    write_json_atomic(dest.with_suffix(".json"), record)
    data = read_bytes(src / "model.zip")
    write_atomic(dest, lambda fh: fh.write(data))
    return dest


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/informative"))
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--out", type=Path, default=Path("results/informative/learned"))
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--ship", action="store_true")
    ap.add_argument("--baselines", default="results/informative/baselines.json")
    ap.add_argument("--reuse", type=Path, default=None,
                    help="an earlier learned.json of the same episodes: keep its references "
                         "and runs, evaluate only the runs it lacks")  # fmt: skip
    args = ap.parse_args(argv)
    if args.episodes < 2:
        print("eval_informative_learned: --episodes must be >= 2", file=sys.stderr)
        return 2
    target = args.out / "learned.json"
    if target.exists() and not args.force:
        print(f"eval_informative_learned: {target} exists (pass --force)", file=sys.stderr)
        return 2
    run_dirs = [(p, a) for a in ALGOS for p in sorted(args.runs.glob(f"{a}-informative-s*"))
                if (p / "model.zip").is_file()]  # fmt: skip
    if not run_dirs:
        print(f"eval_informative_learned: no finished runs in {args.runs}", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)  # a shared machine: extra threads only spin
    t0 = time.perf_counter()
    cfg = InformativeConfig()
    missions = suite_missions(cfg)
    seeds = list(range(args.episodes))
    import json

    baselines = json.loads(Path(args.baselines).read_text(encoding="utf-8"))
    if args.episodes > baselines["episodes"]:
        print(f"eval_informative_learned: --episodes must be <= {baselines['episodes']}, the "
              f"episodes of {args.baselines} (common noise)", file=sys.stderr)  # fmt: skip
        return 2
    old: dict[str, Any] = {"runs": []}
    if args.reuse is not None:
        old = json.loads(args.reuse.read_text(encoding="utf-8"))
        if old["episodes"] != args.episodes:
            print(f"eval_informative_learned: {args.reuse} has {old['episodes']} episodes",
                  file=sys.stderr)  # fmt: skip
            return 2
    refs = old["references"] if args.reuse else references(missions, cfg, seeds, baselines)
    done = {r["run"] for r in old["runs"]}
    todo = [(p, a) for p, a in run_dirs if p.name not in done]
    runs = [*old["runs"], *(evaluate_runs(todo, missions, cfg, seeds, refs) if todo else [])]
    names = [m.name for m in missions]
    summary = summarise(runs, names)
    curves_csv, data = curves(run_dirs)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "per_seed.csv", per_seed_csv(runs))
    write_text_atomic(args.out / "curves.csv", curves_csv)
    figure(data, args.out / "curves.png")
    out = {"env_id": "AUVInformative-v0", "time_budget": cfg.time_budget,
           "episodes": args.episodes, "missions": names, "summary": summary,
           "references": refs, "runs": runs,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    if args.ship:
        out["shipped"] = str(ship(runs, args.runs, summary))
    write_json_atomic(target, out)
    print({a: {k: s[k] for k in ("iqm", "reach_rate")} for a, s in summary.items()})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
