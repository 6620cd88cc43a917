"""Figure and table of the SAC diagnosis runs (``scripts/sac_diagnose.py``).

    python scripts/figure_sac_diagnosis.py [results/sac_diagnosis]

Reads ``<folder>/runs/*/diagnostics.csv`` and ``summary.json``; writes
``<folder>/diagnosis.png`` (entropy bonus against the time cost, critic Q against Monte
Carlo returns, terminated episodes in the buffer window) and ``<folder>/summary.csv``.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from auv_gym.io import write_text_atomic  # noqa: E402

COLUMNS = ("name", "algo", "steps", "overrides", "norm_obs", "eval_mean_return", "eval_se",
           "frac_reached", "frac_lost", "frac_time_limit", "eval_mean_abs_u", "eval_saturated",
           "train_wall_s", "train_cpu_s")  # fmt: skip


def _rows(path: Path) -> list[dict[str, float]]:
    with path.open(encoding="utf-8") as fh:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def main(folder: str = "results/sac_diagnosis") -> int:
    root = Path(folder)
    runs = sorted(p for p in (root / "runs").iterdir() if (p / "diagnostics.csv").is_file())
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for run in runs:
        d = _rows(run / "diagnostics.csv")
        if len(d) < 3:  # stopped early (listed in the table only)
            continue
        t = [r["timesteps"] for r in d]
        (line,) = ax[0].plot(t, [r["ent_coef"] * r["entropy"] for r in d], label=run.name)
        ax[1].plot(t, [r["q_trunc"] for r in d], color=line.get_color(), label=f"{run.name} Q")
        ax[1].plot(t, [r["mc_trunc"] for r in d], ":", color=line.get_color())
        ax[1].plot(t, [r["mc_term"] for r in d], "-.", color=line.get_color())
        ax[2].plot(t, [r["episodes_terminated"] for r in d], color=line.get_color())
    ax[0].axhline(0.05, color="k", lw=0.8, ls="--", label="time cost dt = 0.05")
    ax[0].set(ylabel="entropy bonus alpha * H per step", xlabel="env steps")
    ax[1].set(ylabel="critic Q (solid); MC return: time-limit (:), terminated (-.)",
              xlabel="env steps")  # fmt: skip
    ax[2].set(ylabel="terminated episodes in the buffer window", xlabel="env steps")
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(root / "diagnosis.png", dpi=110)
    lines = [",".join(COLUMNS)]
    for run in runs + [p for p in (root / "runs").iterdir() if p.name == "hjb"]:
        if not (run / "summary.json").is_file():
            continue
        s = json.loads((run / "summary.json").read_text(encoding="utf-8"))
        s["overrides"] = " ".join(s.get("overrides") or [])
        lines.append(",".join(str(s.get(c, "")) for c in COLUMNS))
    write_text_atomic(root / "summary.csv", "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(*sys.argv[1:]))
