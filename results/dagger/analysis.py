"""Tables of results/dagger/README.md from the saved scores (no rollout, seconds of CPU).

    python results/dagger/analysis.py                  # rounds, headroom and labeller tables

1. Rounds: each seed's suite whole-track scores after 3 fits (``patch5``) and 8 fits
   (``rounds8``); the first 3 rounds of a seed are the same run (same seeds, same fit
   stream), so the pair differs only in the 5 further rounds.
2. Headroom: the per-item IQM over seeds x items (rliable's, ``scipy.stats.trim_mean``
   0.25; interval: 2000 stratified bootstrap resamples of the seeds within each item) with
   all items and without the low-headroom ones, beside each item's headroom
   ``(blind - oracle) / blind`` -- a report, not a change of the metric.
3. Labeller: the h = 0.05 oracle's own per-item score on (d) (``labeller32.json``) beside
   the learners' per-item scores.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.stats import trim_mean

HERE = Path(__file__).resolve().parent
TRACKS = {"mission": "missions", "leg": "legs"}
#: Items left out in table 2: in (d) the two legs under 5 % headroom and the short-leg
#: mission the brief names (10 %, 1.5 time units); in (b) the items under 1.5 % (one floored).
LOW = {
    "strong": {"sa_paper_s1_first4", "leg_1", "leg_12"},
    "currents": {"sa_paper_s1_first4", "leg_1", "leg_12"},
}


def scores(run: str) -> dict[int, dict]:
    out = {}
    for p in sorted((HERE / run / "scores").glob("dagger-s*.json")):
        out[int(p.stem.rsplit("-s", 1)[1])] = json.loads(p.read_text())["tiers"]
    return out


def matrix(by_seed: dict, tier: str, track: str, drop: set[str] = frozenset()) -> tuple:
    rows = [r for r in next(iter(by_seed.values()))[tier][TRACKS[track]] if r["name"] not in drop]
    names = [r["name"] for r in rows]
    m = np.array([[{r["name"]: r["score"] for r in s[tier][TRACKS[track]]}[n] for n in names]
                  for s in by_seed.values()])  # fmt: skip
    return names, m


def iqm_ci(m: np.ndarray, reps: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    rng = np.random.default_rng(seed)
    est = float(trim_mean(m.ravel(), 0.25))
    n = m.shape[0]
    boot = [trim_mean(np.take_along_axis(m, rng.integers(0, n, m.shape), 0).ravel(), 0.25)
            for _ in range(reps)]  # fmt: skip
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return est, float(lo), float(hi)


def rounds_table() -> None:
    a, b = scores("patch5"), scores("rounds8")
    print("| seed | tier | mission, 3 fits | mission, 8 fits | leg, 3 fits | leg, 8 fits |")
    print("|---|---|---|---|---|---|")
    for s in sorted(b):
        for tier in ("currents", "strong", "calm"):
            if tier in b[s]:
                x, y = a[s][tier], b[s][tier]
                print(f"| {s} | {tier} | {x['score']:.2f} | {y['score']:.2f} | "
                      f"{x['leg_score']:.2f} | {y['leg_score']:.2f} |")  # fmt: skip


def headroom_table(run: str, only: list[int] | None = None) -> None:
    by_seed = {s: v for s, v in scores(run).items() if only is None or s in only}
    first = next(iter(by_seed.values()))
    print(f"\n{run}: seeds {sorted(by_seed)}")
    print("| tier | track | IQM, all items | IQM, without | left out (headroom) |")
    print("|---|---|---|---|---|")
    for tier in ("currents", "strong"):
        for track, key in TRACKS.items():
            room = {r["name"]: (r["blind_cost"] - r["oracle_cost"]) / r["blind_cost"]
                    for r in first[tier][key]}  # fmt: skip
            drop = LOW[tier] & set(room)
            full = iqm_ci(matrix(by_seed, tier, track)[1])
            part = iqm_ci(matrix(by_seed, tier, track, drop)[1])
            left = ", ".join(f"{n} ({100 * room[n]:.1f} %)" for n in sorted(drop)) or "-"
            print(f"| {tier} | {track} | {full[0]:.2f} [{full[1]:.2f}, {full[2]:.2f}] | "
                  f"{part[0]:.2f} [{part[1]:.2f}, {part[2]:.2f}] | {left} |")  # fmt: skip


def labeller_table() -> None:
    path = HERE / "labeller32.json"
    if not path.is_file():
        return
    lab = json.loads(path.read_text())["strong"]
    runs = {run: scores(run) for run in ("patch5", "rounds8")}
    paired = sorted(set(runs["rounds8"]))  # both columns over the seeds run to 8 fits
    runs = {k: {s: v[s] for s in paired} for k, v in runs.items()}
    print(
        f"\n| (d) item | headroom | labeller h = 0.05 | DAgger 3 fits, mean of seeds {paired} "
        "| DAgger 8 fits, same seeds |"
    )
    print("|---|---|---|---|---|")
    for track, key in TRACKS.items():
        first = next(iter(runs["rounds8"].values()))["strong"][key]
        for r in first:
            n = r["name"]
            room = 100 * (r["blind_cost"] - r["oracle_cost"]) / r["blind_cost"]
            means = [np.mean(matrix(runs[k], "strong", track)[1][:, matrix(runs[k], "strong",
                     track)[0].index(n)]) for k in runs]  # fmt: skip
            print(f"| {n} | {room:.1f} % | {lab[track]['items'][n]:.2f} | {means[0]:.2f} | "
                  f"{means[1]:.2f} |")  # fmt: skip
        t = lab[track]
        iqm = [iqm_ci(matrix(runs[k], "strong", track)[1])[0] for k in runs]
        print(f"| **{track} track, suite's estimator** | | {t['score']:.2f} [{t['ci'][0]:.2f}, "
              f"{t['ci'][1]:.2f}] | | |")  # fmt: skip
        print(
            f"| **{track} track, per-item IQM** | | "
            f"{trim_mean(list(t['items'].values()), 0.25):.2f} | {iqm[0]:.2f} | {iqm[1]:.2f} |"
        )


if __name__ == "__main__":
    rounds_table()
    headroom_table("patch5")
    headroom_table("patch5", sorted(scores("rounds8")))
    headroom_table("rounds8")
    labeller_table()
