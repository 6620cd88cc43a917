"""Learning curves over training seeds: evaluation mean return against env steps and wall time.

A training run folder (``auv-gym train``, :func:`baselines.training.train`) holds

- ``eval/evaluations.npz`` (SB3's ``EvalCallback`` format): ``timesteps`` ``(E,)`` and
  ``results`` ``(E, N)``, the returns of the same ``N`` seeded evaluation episodes at
  each of the ``E`` evaluations;
- ``args.json``: ``args.preset``, ``args.seed`` and, for an off-policy run, ``args.algo``
  (``model.json``'s ``preset``, ``seed``, ``algo`` are the fallback; a run without an
  algorithm field is named by its checkpoint sidecars, else it is PPO);
- the recorded ``(steps, cumulative wall seconds)`` pairs: the checkpoint sidecars
  ``checkpoints/<algo>_<n>_steps.json`` and ``eval/best_model.json`` (``num_timesteps``,
  ``wall_time_s``) and the final ``model.json`` (``total_timesteps``, ``wall_time_s``).

One run: ``R_e = mean_i results[e, i]``, ``SE_e = std_i(results[e]) / sqrt(N)`` (ddof 1),
and the wall time at ``n`` steps ``t(n)``, linear in the recorded pairs starting from
``(0, 0)``; past the last recorded pair ``t`` is NaN (not extrapolated).

A group, one ``(algo, preset)`` with ``S`` seeds, on the step grid ``G``: the seeds'
common evaluation steps when they all evaluated at the same steps; otherwise the union
of their steps inside ``[max_s first_s, min_s last_s]`` (the range every seed covers),
each seed's ``R_s`` linearly interpolated there (the points flagged ``interpolated``).
At ``g`` in ``G``: the mean ``m_g = (1/S) sum_s R_s(g)``; the band either the min and max
over seeds (``"minmax"``) or ``m_g -+ SE_g``, ``SE_g = std_s(R_s(g)) / sqrt(S)`` (ddof 1,
``"se"``; NaN for one seed); the wall time ``T_g = (1/S) sum_s t_s(g)`` (NaN where a
seed has none), where the wall-time panel places the point.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.files import open_regular, read_text
from auv_gym.io import write_atomic, write_text_atomic
from auv_gym.validation import require_extra
from baselines.shipped import check_record_keys

#: A checkpoint sidecar ``<algo>_<n>_steps.json``.
SIDECAR = re.compile(r"^(?P<algo>[a-z0-9]+)_(?P<steps>[0-9]+)_steps\.json$")
#: The band kinds of :func:`combine`.
BANDS = ("minmax", "se")
BAND_LABELS = {"minmax": "min-max over seeds", "se": "± 1 SE over seeds"}


def read_json(path: Path) -> dict[str, Any]:
    """A JSON object; a missing or unreadable file is a ``ValueError`` naming it."""
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    try:
        obj = json.loads(read_text(path))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not readable JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(obj).__name__}")
    return obj


def load_curve(run: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(timesteps, mean return, standard error over episodes)``, each ``(E,)``."""
    path = Path(run) / "eval" / "evaluations.npz"
    if not path.is_file():
        raise ValueError(f"{path}: no such file (the run has no evaluations)")
    try:
        with open_regular(path) as fh, np.load(fh) as data:
            steps = np.asarray(data["timesteps"], dtype=np.float64).reshape(-1)
            results = np.asarray(data["results"], dtype=np.float64)
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not an evaluations file ({exc!r})") from None
    if results.ndim == 1:
        results = results[:, None]
    if steps.size == 0 or results.ndim != 2 or results.shape[0] != steps.size:
        raise ValueError(f"{path} holds no evaluations (timesteps {steps.shape}, "
                         f"results {results.shape})")  # fmt: skip
    if np.any(np.diff(steps) <= 0):
        raise ValueError(f"{path}: timesteps must increase; got {steps.astype(int).tolist()}")
    results = results.reshape(steps.size, -1)
    n = results.shape[1]
    se = results.std(axis=1, ddof=1) / math.sqrt(n) if n > 1 else np.zeros(steps.size)
    return steps, results.mean(axis=1), se


def _sidecars(run: Path, algo: str | None) -> list[tuple[str, Path]]:
    found = []
    for path in sorted((run / "checkpoints").glob("*_steps.json")):
        m = SIDECAR.match(path.name)
        if m and (algo is None or m["algo"] == algo):
            found.append((m["algo"], path))
    return found


def wall_clock(run: Path, algo: str | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """Recorded ``(steps, wall seconds)`` pairs from ``(0, 0)``, by steps, each ``(K,)``
    (module docstring); ``algo`` picks the sidecars ``<algo>_*``. ``None`` if none."""
    run = Path(run)
    pairs = {0.0: 0.0}
    files = [p for _, p in _sidecars(run, algo)] + [run / "eval" / "best_model.json"]
    for path in files:
        if path.is_file():
            meta = read_json(path)
            if meta.get("wall_time_s") is not None and meta.get("num_timesteps") is not None:
                pairs[float(meta["num_timesteps"])] = float(meta["wall_time_s"])
    if (run / "model.json").is_file():
        rec = read_json(run / "model.json")
        if rec.get("wall_time_s") is not None and rec.get("total_timesteps") is not None:
            pairs[float(rec["total_timesteps"])] = float(rec["wall_time_s"])
    if len(pairs) < 2:
        return None
    steps = np.array(sorted(pairs))
    return steps, np.array([pairs[s] for s in steps])


def wall_at(clock: tuple[np.ndarray, np.ndarray] | None, steps: np.ndarray) -> np.ndarray:
    """``t(steps)``: linear in ``clock``'s pairs, NaN past the last one (or without any)."""
    steps = np.asarray(steps, dtype=np.float64)
    if clock is None:
        return np.full(steps.shape, np.nan)
    out = np.interp(steps, clock[0], clock[1])
    return np.where(steps > clock[0][-1], np.nan, out)


@dataclass(frozen=True)
class RunCurve:
    """One run's curve: ``steps``, ``mean``, ``se`` each ``(E,)``; ``clock`` its pairs."""

    run: Path
    algo: str
    preset: str
    seed: int
    steps: np.ndarray
    mean: np.ndarray
    se: np.ndarray
    n_episodes: int
    clock: tuple[np.ndarray, np.ndarray] | None


def run_info(run: Path) -> tuple[str, str, int]:
    """``(algo, preset, seed)`` of a run folder (module docstring)."""
    run = Path(run)
    args = read_json(run / "args.json")
    record = read_json(run / "model.json") if (run / "model.json").is_file() else {}
    check_record_keys(args, str(run / "args.json"))
    check_record_keys(record, str(run / "model.json"))
    fields = dict(record)
    fields.update({k: v for k, v in (args.get("hyperparams") or {}).items() if v is not None})
    fields.update({k: v for k, v in (args.get("args") or {}).items() if v is not None})
    algo = str(fields.get("algo") or "").lower()
    if not algo:
        named = sorted({a for a, _ in _sidecars(run, None)})
        if len(named) > 1:
            raise ValueError(f"{run}: checkpoints of several algorithms {named} and no 'algo'")
        algo = named[0] if named else "ppo"
    for key in ("preset", "seed"):
        if key not in fields:
            raise ValueError(f"{run / 'args.json'}: no {key!r} in 'args' (nor in model.json)")
    try:
        seed = int(fields["seed"])
    except (TypeError, ValueError):
        raise ValueError(f"{run / 'args.json'}: seed must be an integer; got "
                         f"{fields['seed']!r}") from None  # fmt: skip
    return algo, str(fields["preset"]), seed


def load_run(run: str | Path) -> RunCurve:
    """:class:`RunCurve` of a run folder."""
    run = Path(run)
    if not run.is_dir():
        raise ValueError(f"{run}: not a run folder")
    algo, preset, seed = run_info(run)
    steps, mean, se = load_curve(run)
    with open_regular(run / "eval" / "evaluations.npz") as fh, np.load(fh) as data:
        n = int(np.asarray(data["results"]).reshape(steps.size, -1).shape[1])
    return RunCurve(run, algo, preset, seed, steps, mean, se, n, wall_clock(run, algo))


def group_runs(runs: Iterable[RunCurve]) -> dict[tuple[str, str], list[RunCurve]]:
    """Runs by ``(algo, preset)``, in order of first appearance, seeds ascending; a seed
    given twice in a group is a ``ValueError`` naming both runs."""
    groups: dict[tuple[str, str], list[RunCurve]] = {}
    for r in runs:
        group = groups.setdefault((r.algo, r.preset), [])
        twin = next((o for o in group if o.seed == r.seed), None)
        if twin is not None:
            raise ValueError(f"{r.algo} {r.preset} seed {r.seed} twice: {twin.run} and {r.run}")
        group.append(r)
    return {k: sorted(v, key=lambda r: r.seed) for k, v in groups.items()}


@dataclass(frozen=True)
class GroupCurve:
    """One ``(algo, preset)`` over its seeds on the grid ``steps`` ``(G,)``: ``returns``
    and ``wall`` ``(S, G)`` per seed; ``mean``, ``low``, ``high``, ``wall_mean`` ``(G,)``;
    ``interpolated`` ``(G,)``: a seed did not evaluate at that step."""

    algo: str
    preset: str
    band: str
    runs: list[RunCurve]
    steps: np.ndarray
    returns: np.ndarray
    wall: np.ndarray
    interpolated: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    wall_mean: np.ndarray

    @property
    def seeds(self) -> list[int]:
        return [r.seed for r in self.runs]


def common_grid(runs: Sequence[RunCurve]) -> tuple[np.ndarray, np.ndarray]:
    """``(G, interpolated)`` of the module docstring, each ``(G,)``."""
    first = runs[0].steps
    if all(r.steps.shape == first.shape and np.array_equal(r.steps, first) for r in runs):
        return first.copy(), np.zeros(first.size, dtype=bool)
    lo = max(float(r.steps[0]) for r in runs)
    hi = min(float(r.steps[-1]) for r in runs)
    union = np.unique(np.concatenate([r.steps for r in runs]))
    grid = union[(union >= lo) & (union <= hi)]
    if grid.size == 0:
        spans = {str(r.run): [float(r.steps[0]), float(r.steps[-1])] for r in runs}
        raise ValueError(f"{runs[0].algo} {runs[0].preset}: the seeds' evaluation steps do "
                         f"not overlap ({spans})")  # fmt: skip
    missing = np.array([any(not np.isin(g, r.steps) for r in runs) for g in grid], dtype=bool)
    return grid, missing


def combine(runs: Sequence[RunCurve], band: str = "minmax") -> GroupCurve:
    """The :class:`GroupCurve` of one group's runs (module docstring)."""
    if band not in BANDS:
        raise ValueError(f"band must be one of {list(BANDS)}; got {band!r}")
    if not runs:
        raise ValueError("combine: no runs")
    if len({(r.algo, r.preset) for r in runs}) != 1:
        raise ValueError("combine: runs of several (algo, preset) groups; group_runs first")
    grid, interpolated = common_grid(runs)
    returns = np.stack([np.interp(grid, r.steps, r.mean) for r in runs])
    wall = np.stack([wall_at(r.clock, grid) for r in runs])
    mean = returns.mean(axis=0)
    if band == "minmax":
        low, high = returns.min(axis=0), returns.max(axis=0)
    else:
        s = len(runs)
        se = returns.std(axis=0, ddof=1) / math.sqrt(s) if s > 1 else np.full(grid.size, np.nan)
        low, high = mean - se, mean + se
    return GroupCurve(runs[0].algo, runs[0].preset, band, list(runs), grid, returns, wall,
                      interpolated, mean, low, high, wall.mean(axis=0))  # fmt: skip


def _num(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ""


def curves_csv(g: GroupCurve) -> str:
    """A group's CSV: per grid step the mean, band, mean wall time, the flag, then each
    seed's return and wall time (``seed<k>_return``, ``seed<k>_wall_s``; NaN blank)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    head = ["timesteps", "n_seeds", "mean_return", f"band_low_{g.band}", f"band_high_{g.band}",
            "wall_time_s_mean", "interpolated"]  # fmt: skip
    for s in g.seeds:
        head += [f"seed{s}_return", f"seed{s}_wall_s"]
    w.writerow(head)
    for j, step in enumerate(g.steps):
        row = [int(step), len(g.runs), _num(g.mean[j]), _num(g.low[j]), _num(g.high[j]),
               _num(g.wall_mean[j]), bool(g.interpolated[j])]  # fmt: skip
        for i in range(len(g.runs)):
            row += [_num(g.returns[i, j]), _num(g.wall[i, j])]
        w.writerow(row)
    return buf.getvalue()


def file_stem(text: str) -> str:
    """``text`` with every character other than ``[A-Za-z0-9._-]`` replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", text)


def output_paths(groups: Iterable[GroupCurve], out_dir: Path) -> dict[str, Path]:
    """``learning_<preset>.png`` per preset and ``learning_<algo>_<preset>.csv`` per
    group, keyed ``png:<preset>`` / ``csv:<algo>:<preset>``."""
    out: dict[str, Path] = {}
    for g in groups:
        out[f"png:{g.preset}"] = out_dir / f"learning_{file_stem(g.preset)}.png"
        out[f"csv:{g.algo}:{g.preset}"] = out_dir / f"learning_{file_stem(g.algo)}_" \
            f"{file_stem(g.preset)}.csv"  # fmt: skip
    return out


COLORS = {"ppo": "tab:blue", "sac": "tab:orange", "td3": "tab:green"}


def _label(g: GroupCurve) -> str:
    eps = sorted({r.n_episodes for r in g.runs})
    note = "; interpolated to common steps" if g.interpolated.any() else ""
    if any(r.steps[0] < g.steps[0] or r.steps[-1] > g.steps[-1] for r in g.runs):
        note += "; cut to the steps every seed reached"
    return (f"{g.algo.upper()} mean of {len(g.runs)} seeds, band {BAND_LABELS[g.band]} "
            f"({'/'.join(map(str, eps))} episodes per evaluation{note})")  # fmt: skip


def draw_preset(groups: Sequence[GroupCurve], references: Sequence[tuple[str, float]] = ()) -> Any:
    """One preset's figure: the groups' mean and band against env steps (left) and the
    mean wall time (right), each seed as a thin line; ``references`` as dashed lines."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.4), sharey=True)
    extra = ["k", "tab:red", "tab:purple", "tab:brown"]
    for k, g in enumerate(groups):
        color = COLORS.get(g.algo) or extra[(k + 1) % len(extra)]
        panels = [(g.steps / 1e6, [g.steps / 1e6] * len(g.runs)),
                  (g.wall_mean / 60.0, list(g.wall / 60.0))]  # fmt: skip
        for ax, (x, per_seed) in zip(axes, panels, strict=True):
            ok = np.isfinite(x)
            ax.fill_between(x[ok], g.low[ok], g.high[ok], color=color, alpha=0.2, lw=0)
            ax.plot(x[ok], g.mean[ok], color=color, lw=1.5, label=_label(g))
            for i, xi in enumerate(per_seed):
                fine = np.isfinite(xi)
                ax.plot(xi[fine], g.returns[i][fine], color=color, lw=0.5, alpha=0.45)
    for (name, value), color in zip(references, extra, strict=False):
        for ax in axes:
            ax.axhline(value, color=color, ls="--", lw=1.0, label=name)
    axes[0].set_xlabel("env steps (millions)")
    axes[1].set_xlabel("wall time (minutes; mean over seeds at each evaluation step)")
    if not any(np.isfinite(g.wall_mean).any() for g in groups):
        axes[1].text(0.5, 0.5, "no wall time recorded", ha="center", transform=axes[1].transAxes)
    lows = np.concatenate([g.low[np.isfinite(g.low)] for g in groups] + [g.mean for g in groups])
    top = max([float(np.nanmax(np.r_[g.high, g.mean])) for g in groups]
              + [v for _, v in references])  # fmt: skip
    bottom = min([float(np.percentile(lows, 10))] + [v for _, v in references])
    pad = 0.1 * (top - bottom) or 1.0
    axes[0].set_ylim(bottom - pad, top + pad)  # early, far-off evaluations would squash the rest
    axes[0].set_ylabel("evaluation mean return")
    for ax in axes:
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=1, frameon=False)
    fig.suptitle(f"preset {groups[0].preset}: deterministic evaluation, thin lines one seed each",
                 fontsize=9)  # fmt: skip
    fig.tight_layout(rect=(0.0, 0.04 + 0.035 * len(labels), 1.0, 1.0))
    return fig


def write_curves(
    runs: Sequence[str | Path],
    out_dir: str | Path,
    *,
    band: str = "minmax",
    force: bool = False,
    references: Sequence[tuple[str, float]] = (),
) -> dict[str, Path]:
    """Load, group and combine ``runs``; write one PNG per preset and one CSV per group
    (:func:`output_paths`) into ``out_dir``, each atomically. Every check comes first:
    a ``ValueError`` names a bad run file, or the first output that exists unless ``force``."""
    matplotlib = require_extra("matplotlib", "plot", "learning-curve figures")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if band not in BANDS:
        raise ValueError(f"band must be one of {list(BANDS)}; got {band!r}")
    if not runs:
        raise ValueError("runs: give at least one run folder")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir: {out_dir} exists and is not a folder")
    groups = [combine(v, band) for v in group_runs(load_run(r) for r in runs).values()]
    paths = output_paths(groups, out_dir)
    existing = [p for p in paths.values() if p.exists()]
    if existing and not force:
        raise ValueError(f"{existing[0]} exists; pass --force to overwrite it")
    out_dir.mkdir(parents=True, exist_ok=True)
    for g in groups:
        write_text_atomic(paths[f"csv:{g.algo}:{g.preset}"], curves_csv(g))
    for preset in dict.fromkeys(g.preset for g in groups):
        fig = draw_preset([g for g in groups if g.preset == preset], references)
        buf = io.BytesIO()
        fig.savefig(buf, dpi=130, format="png")
        plt.close(fig)
        write_atomic(paths[f"png:{preset}"], _writer(buf.getvalue()))
    return paths


def _writer(data: bytes) -> Any:
    return lambda fh: fh.write(data)
