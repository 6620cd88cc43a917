"""Score the learned ``AUVInformative-v0`` agents (issue 19) on the informative suite.

    python scripts/eval_informative_learned.py [--runs runs/informative] [--episodes 32]
        [--tier informative] [--out results/informative/learned] [--force] [--ship]

Every run ``<runs>/<algo>-<preset>-s<seed>/model.zip`` (``results/informative/learned/
sweep.yml``; presets ``informative`` and ``informative_cnn``) flies the tier's missions of
the suite shipped in the package (``auv_gym.benchmark.load_informative_suite``) on the
suite's episode seeds, paired with the shipped references on the same seeds (common
noise). All runs of one observation type share one vector env per mission (block ``k`` of
``episodes`` sub-envs is run ``k``'s); :func:`auv_gym.benchmark.informative_scoring.
paired_score` scores them exactly as ``auv_gym.benchmark.evaluate(policy, tier=...)``
does, and the first run is also scored through ``evaluate`` itself: the two must agree.

Per run: the benchmark score (0 = the paper's decoupled method, 1 = the tier's strongest
baseline), the per-mission scores, reach rates and end reasons. Per agent kind, rliable's
IQM, mean and median with 95 % stratified-bootstrap intervals of the benchmark scores over
seeds, and of the per-mission scores over seeds x missions (strata: the missions). Writes ``learned.json`` (everything), ``per_seed.csv``, ``curves.csv``
and ``curves.png`` (learning curves against env steps and wall time). ``--ship``: the PPO
seed of highest benchmark score to ``baselines/models/informative/ppo_informative.zip``
with its record (selected on the suite itself: the claim is the IQM over seeds).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.benchmark.informative_scoring import paired_score
from auv_gym.benchmark.informative_suite import (
    INFORMATIVE_VERSION,
    load_informative_references,
    load_informative_suite,
    run_mission,
)
from auv_gym.files import read_bytes
from auv_gym.io import write_atomic, write_json_atomic, write_text_atomic
from baselines.informative.learned import BlockAgent, load_curves, seed_statistics

#: Agent kinds: (algorithm, preset, observation type).
KINDS = {"ppo": ("ppo", "informative", "flat"), "sac": ("sac", "informative", "flat"),
         "ppo_cnn": ("ppo", "informative_cnn", "dict")}  # fmt: skip
SHIP_DIR = Path("baselines/models/informative")


def load_model(path: Path, algo: str) -> Any:
    from stable_baselines3 import PPO, SAC

    classes: dict[str, Any] = {"ppo": PPO, "sac": SAC}
    return classes[algo].load(str(path), device="cpu")


def find_runs(runs_dir: Path) -> list[dict[str, Any]]:
    """The finished runs of every kind, with their training records."""
    out = []
    for kind, (algo, preset, obs_type) in KINDS.items():
        for p in sorted(runs_dir.glob(f"{algo}-{preset}-s*")):
            if (p / "model.zip").is_file():
                rec = json.loads((p / "model.json").read_text(encoding="utf-8"))
                out.append({"run": p.name, "path": str(p), "kind": kind, "algo": algo,
                            "obs_type": obs_type, "seed": int(rec["seed"]),
                            "total_timesteps": int(rec["total_timesteps"]),
                            "wall_time_s": rec.get("wall_time_s"),
                            "model_sha256": sha256_file(p / "model.zip")})  # fmt: skip
    return out


def sha256_file(path: Path) -> str:
    return hashlib.sha256(read_bytes(path)).hexdigest()


def reuse(runs: list[dict[str, Any]], old: dict[str, Any], tier: str, episodes: int) -> int:
    """Take the episodes of the runs an earlier ``learned.json`` flew with the same model on
    the same suite, tier and episodes; returns how many."""
    if (old.get("suite_version"), old.get("tier"), old.get("episodes")) != (
        INFORMATIVE_VERSION, tier, episodes,
    ):  # fmt: skip
        return 0
    done = {r["run"]: r for r in old["runs"] if "model_sha256" in r}
    n = 0
    for r in runs:
        o = done.get(r["run"])
        if o is not None and o["model_sha256"] == r["model_sha256"]:
            r["missions"] = {m: {k: ep[k] for k in ("delivered", "information", "measurements",
                                                   "time", "reason")}
                             for m, ep in o["missions"].items()}  # fmt: skip
            n += 1
    return n


def _block(rec: dict[str, Any], k: int, n: int) -> dict[str, Any]:
    return {key: v[k * n : (k + 1) * n] for key, v in rec.items()
            if isinstance(v, np.ndarray) and v.shape[:1] and v.shape[0] % n == 0}  # fmt: skip


def episodes_of(rec: dict[str, Any]) -> dict[str, Any]:
    """One run's episodes on one mission (per-episode lists)."""
    out: dict[str, Any] = {k: [float(x) for x in rec[k]]
                           for k in ("delivered", "information", "measurements", "time")}  # fmt: skip
    out["reason"] = [str(x) for x in rec["reason"]]
    return out


def score_mission(ep: dict[str, Any], paper: np.ndarray, best: np.ndarray) -> None:
    """Add the summary and the paired score against the references to ``ep``."""
    d = np.array(ep["delivered"])
    sc, ci = paired_score([d], [paper], [best])
    reasons, counts = np.unique(np.array(ep["reason"]), return_counts=True)
    ep.update({
        "delivered_mean": float(d.mean()),
        "reach_rate": float(np.mean(np.array(ep["reason"]) == "reached")),
        "measurements_mean": float(np.mean(ep["measurements"])),
        "time_mean": float(np.mean(ep["time"])), "score": float(sc), "score_ci": list(ci),
        "paper_mean": float(paper.mean()), "strongest_mean": float(best.mean()),
        "minus_paper": {"mean": float((d - paper).mean()),
                        "se": float((d - paper).std(ddof=1) / np.sqrt(d.size))},
        "reasons": {str(r): int(c) for r, c in zip(reasons, counts, strict=True)},
    })  # fmt: skip


def roll_out(runs: list[dict[str, Any]], tier: str, episodes: int) -> None:
    """Fly every run on every mission of ``tier`` (see the module docstring)."""
    t = load_informative_suite()[0][tier]
    seeds = list(t.seeds[:episodes])
    for obs_type in ("flat", "dict"):
        mine = [r for r in runs if r["obs_type"] == obs_type]
        if not mine:
            continue
        cfg = t.config.replace(obs_type=obs_type)
        agent = BlockAgent([load_model(Path(r["path"]) / "model.zip", r["algo"]) for r in mine],
                           len(seeds))  # fmt: skip
        for m in t.missions:
            t0 = time.perf_counter()
            rec = run_mission(agent.act, cfg, m, seeds * len(mine))
            for k, r in enumerate(mine):
                r.setdefault("missions", {})[m.name] = episodes_of(_block(rec, k, len(seeds)))
            print(f"{m.name} ({obs_type}, {time.perf_counter() - t0:.0f} s): " + "  ".join(
                f"{r['run']} {np.mean(r['missions'][m.name]['delivered']):.2f}" for r in mine),
                flush=True)  # fmt: skip


def score_runs(runs: list[dict[str, Any]], tier: str, episodes: int) -> None:
    """Every run's per-mission and benchmark scores against the shipped references."""
    t = load_informative_suite()[0][tier]
    refs = load_informative_references(tier)
    names = [m.name for m in t.missions]
    p = [refs.delivered["paper"][n][:episodes] for n in names]
    s = [refs.delivered[refs.strongest][n][:episodes] for n in names]
    for r in runs:
        for n, pp, ss in zip(names, p, s, strict=True):
            score_mission(r["missions"][n], pp, ss)
        a = [np.array(r["missions"][n]["delivered"]) for n in names]
        sc, ci = paired_score(a, p, s)
        r["score"], r["score_ci"] = float(sc), list(ci)
        r["reach_rate"] = float(np.mean([r["missions"][n]["reach_rate"] for n in names]))


def check_against_evaluate(run: dict[str, Any], tier: str, episodes: int) -> dict[str, Any]:
    """``auv_gym.benchmark.evaluate`` on one run: its score must equal the batched one."""
    from auv_gym.benchmark import evaluate

    obs = {"obs_type": "dict"} if run["obs_type"] == "dict" else None
    res = evaluate(load_model(Path(run["path"]) / "model.zip", run["algo"]), tier=tier,
                   episodes=episodes, obs_config=obs)  # fmt: skip
    if abs(res.score - run["score"]) > 1e-9:
        raise RuntimeError(f"{run['run']}: evaluate() scores {res.score}, the batched "
                           f"rollout {run['score']}")  # fmt: skip
    print(f"check: {res.summary_line()} (= the batched rollout)", flush=True)
    return res.to_dict()


def summarise(runs: list[dict[str, Any]], names: list[str]) -> dict[str, Any]:
    """Per kind: rliable IQM / mean / median of the per-mission scores over seeds x
    missions, P(X > paper), the benchmark scores, reach rates, end reasons."""
    out: dict[str, Any] = {}
    for kind in KINDS:
        mine = [r for r in runs if r["kind"] == kind]
        if not mine:
            continue
        x = np.array([[r["missions"][n]["score"] for n in names] for r in mine])
        st = seed_statistics(x, np.zeros((1, len(names))))
        st["per_mission_mean_score"] = dict(zip(names, x.mean(axis=0).tolist(), strict=True))
        st["benchmark_scores"] = [r["score"] for r in mine]
        api = seed_statistics(np.array([[r["score"]] for r in mine]), np.zeros((1, 1)))
        st["benchmark_score_over_seeds"] = {k: api[k] for k in ("iqm", "mean", "median")}
        st["reach_rate"] = float(np.mean([r["reach_rate"] for r in mine]))
        st["reach_rate_per_mission"] = {
            n: float(np.mean([r["missions"][n]["reach_rate"] for r in mine])) for n in names
        }
        reasons: dict[str, int] = {}
        for r in mine:
            for m in r["missions"].values():
                for k, c in m["reasons"].items():
                    reasons[k] = reasons.get(k, 0) + c
        st["reasons"] = reasons
        out[kind] = st
    return out


def per_seed_csv(runs: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["kind", "seed", "mission", "delivered_mean", "paper_mean", "strongest_mean",
                "score", "reach_rate", "measurements_mean", "time_mean", "minus_paper_mean",
                "minus_paper_se", "benchmark_score"])  # fmt: skip
    for r in runs:
        for name, m in r["missions"].items():
            w.writerow([r["kind"], r["seed"], name, f"{m['delivered_mean']:.4f}",
                        f"{m['paper_mean']:.4f}", f"{m['strongest_mean']:.4f}",
                        f"{m['score']:.4f}", f"{m['reach_rate']:.4f}",
                        f"{m['measurements_mean']:.2f}", f"{m['time_mean']:.2f}",
                        f"{m['minus_paper']['mean']:.4f}", f"{m['minus_paper']['se']:.4f}",
                        f"{r['score']:.4f}"])  # fmt: skip
    return buf.getvalue()


def _ci(st: dict[str, Any]) -> str:
    return f"{st['estimate']:+.2f} [{st['ci'][0]:+.2f}, {st['ci'][1]:+.2f}]"


def tables_md(runs: list[dict[str, Any]], summary: dict[str, Any], names: list[str]) -> str:
    """``tables.md``: the per-seed and the over-seeds tables of the README."""
    m0 = runs[0]["missions"]
    head = " | ".join(f"{n} (paper {m0[n]['paper_mean']:.2f}, best {m0[n]['strongest_mean']:.2f})"
                      for n in names)  # fmt: skip
    lines = [f"| run | {head} | benchmark score | reach |", "|---" * (len(names) + 3) + "|"]
    for r in runs:
        cells = []
        for n in names:
            m = r["missions"][n]
            bad = ", ".join(f"{k} {v}" for k, v in sorted(m["reasons"].items()) if k != "reached")
            k = len(m["delivered"])
            cells.append(f"{m['delivered_mean']:.2f} ({round(m['reach_rate'] * k)}/{k}"
                         f"{'; ' + bad if bad else ''})")  # fmt: skip
        lines.append(f"| {r['run']} | {' | '.join(cells)} | {r['score']:+.3f} "
                     f"[{r['score_ci'][0]:+.2f}, {r['score_ci'][1]:+.2f}] | "
                     f"{100 * r['reach_rate']:.0f} % |")  # fmt: skip
    lines += ["", "| agent | IQM benchmark score (over seeds) | mean benchmark score | IQM "
              "per-mission score (seeds x missions) | mean per-mission score | P(X > paper) "
              "| reach | " + " | ".join(f"mean score {n}" for n in names) + " |",
              "|---" * (7 + len(names)) + "|"]  # fmt: skip
    for kind, st in summary.items():
        b = st["benchmark_score_over_seeds"]
        per = " | ".join(f"{st['per_mission_mean_score'][n]:+.2f}" for n in names)
        lines.append(f"| {kind} x {st['n_seeds']} | {_ci(b['iqm'])} | {_ci(b['mean'])} | "
                     f"{_ci(st['iqm'])} | {_ci(st['mean'])} | "
                     f"{_ci(st['p_better_than_reference'])} | {100 * st['reach_rate']:.0f} % | "
                     f"{per} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def curves(runs: list[dict[str, Any]]) -> tuple[str, dict[str, Any]]:
    """``curves.csv`` (run, kind, env steps, wall s, return) and the arrays for the figure."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["run", "curve", "env_steps", "wall_s", "return"])
    data: dict[str, Any] = {}
    for r in runs:
        try:
            c = load_curves(Path(r["path"]))
        except FileNotFoundError as exc:  # a run trained without --tensorboard
            print(f"no curve: {exc}")
            continue
        data[r["run"]] = c
        for kind, arr in c.items():
            for s, t, v in arr:
                w.writerow([r["run"], kind, int(s), f"{t:.1f}", f"{v:.4f}"])
    return buf.getvalue(), data


def figure(data: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharey="row")
    colors = {"ppo-informative_cnn": "C2", "ppo": "C0", "sac": "C3"}
    for name, c in data.items():
        color = next(v for k, v in colors.items() if name.startswith(k))
        for row, kind in enumerate(("train_return", "eval_return")):
            arr = c[kind]
            if len(arr):
                axes[row, 0].plot(arr[:, 0], arr[:, 2], color=color, alpha=0.7, lw=1)
                axes[row, 1].plot(arr[:, 1] / 60, arr[:, 2], color=color, alpha=0.7, lw=1)
    axes[0, 0].set_ylabel("training return (env reward, dt 0.2)")
    axes[1, 0].set_ylabel("eval delivered info (random fields, dt 0.02)")
    axes[1, 0].set_xlabel("env steps")
    axes[1, 1].set_xlabel("wall minutes (nice 19, shared 2-core machine)")
    n = {k: sum(x.startswith(k + "-informative-") for x in data) for k in ("ppo", "sac")}
    n_cnn = sum(x.startswith("ppo-informative_cnn") for x in data)
    fig.suptitle(f"AUVInformative-v0 learned agents (blue PPO x {n['ppo']}, red SAC x "
                 f"{n['sac']}, green PPO-CNN x {n_cnn})")  # fmt: skip
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, lambda fh: fh.write(buf.getvalue()))


def ship(runs: list[dict[str, Any]], summary: dict[str, Any], tier: str) -> Path:
    """The PPO (MLP) seed of highest benchmark score, with a record of why."""
    best = max((r for r in runs if r["kind"] == "ppo"), key=lambda r: r["score"])
    src = Path(best["path"])
    record = json.loads((src / "model.json").read_text(encoding="utf-8"))
    record["env_id"] = "AUVInformative-v0"
    record["selection"] = {
        "why": f"highest benchmark score on {INFORMATIVE_VERSION} tier {tier} of the "
               f"{len(summary['ppo']['benchmark_scores'])} PPO seeds (selected on the suite "
               "itself: the claim is the IQM over seeds in results/informative/learned, "
               "not this seed)",
        "suite_version": INFORMATIVE_VERSION, "tier": tier, "score": best["score"],
        "missions": {n: {k: m[k] for k in ("score", "delivered_mean", "reach_rate")}
                     for n, m in best["missions"].items()},
        "ppo_iqm": summary["ppo"]["iqm"],
    }  # fmt: skip
    dest = SHIP_DIR / "ppo_informative.zip"
    write_json_atomic(dest.with_suffix(".json"), record)
    data = read_bytes(src / "model.zip")
    write_atomic(dest, lambda fh: fh.write(data))
    return dest


def _args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/informative"))
    ap.add_argument("--episodes", type=int, default=0, help="per mission; 0 = all")
    ap.add_argument("--tier", default="informative")
    ap.add_argument("--out", type=Path, default=Path("results/informative/learned"))
    ap.add_argument("--force", action="store_true", help="replace an existing learned.json")
    ap.add_argument("--ship", action="store_true", help="ship the best PPO seed (overwrites)")
    ap.add_argument(
        "--check",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="score the first run through auv_gym.benchmark.evaluate as well",
    )
    ap.add_argument("--reuse", type=Path, default=None,
                    help="an earlier learned.json: reuse the episodes of its runs with the "
                         "same model, suite, tier and episodes; fly only the others")  # fmt: skip
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = _args(argv)
    tiers, _ = load_informative_suite()
    if args.tier not in tiers:
        print(f"eval_informative_learned: --tier must be one of {sorted(tiers)}", file=sys.stderr)
        return 2
    n_seeds = len(tiers[args.tier].seeds)
    episodes = args.episodes or n_seeds
    if not 2 <= episodes <= n_seeds:
        print(f"eval_informative_learned: --episodes must be in [2, {n_seeds}]", file=sys.stderr)
        return 2
    target = args.out / "learned.json"
    if target.exists() and not args.force:
        print(f"eval_informative_learned: {target} exists (pass --force)", file=sys.stderr)
        return 2
    runs = find_runs(args.runs)
    if not runs:
        print(f"eval_informative_learned: no finished runs in {args.runs}", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)  # a shared machine: extra threads only spin
    t0 = time.perf_counter()
    kept = reuse(runs, json.loads(args.reuse.read_text(encoding="utf-8")), args.tier,
                 episodes) if args.reuse else 0  # fmt: skip
    print(f"{kept} runs' episodes reused from {args.reuse}; flying {len(runs) - kept}")
    roll_out([r for r in runs if "missions" not in r], args.tier, episodes)
    score_runs(runs, args.tier, episodes)
    check = check_against_evaluate(runs[0], args.tier, episodes) if args.check else None
    names = [m.name for m in tiers[args.tier].missions]
    summary = summarise(runs, names)
    curves_csv, data = curves(runs)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "per_seed.csv", per_seed_csv(runs))
    write_text_atomic(args.out / "tables.md", tables_md(runs, summary, names))
    write_text_atomic(args.out / "curves.csv", curves_csv)
    figure(data, args.out / "curves.png")
    out = {"env_id": "AUVInformative-v0", "suite_version": INFORMATIVE_VERSION,
           "tier": args.tier, "time_budget": tiers[args.tier].config.time_budget,
           "episodes": episodes, "missions": names, "summary": summary,
           "evaluate_check": check, "runs": runs,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    if args.ship:
        out["shipped"] = str(ship(runs, summary, args.tier))
    write_json_atomic(target, out)
    for k, s in summary.items():
        print(
            k,
            "IQM of the per-mission scores",
            s["iqm"],
            "IQM of the benchmark scores",
            s["benchmark_score_over_seeds"]["iqm"],
            "reach",
            s["reach_rate"],
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
