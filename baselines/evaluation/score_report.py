"""The normalised-score tables of a report (Markdown and ``scores.csv``), and the number
formats every table of :mod:`baselines.evaluation.report` shares."""

from __future__ import annotations

import csv
import io
import math

from baselines.evaluation.missions import is_cut_kind
from baselines.evaluation.score import ORACLE_SCOPE, NormalisedScore
from baselines.evaluation.stats import Interval, Rate
from baselines.evaluation.summary import Summary


def fmt_ci(stat: Interval, digits: int = 2) -> str:
    """``mean ± half-width`` (the mean alone when the half-width is infinite; ``n/a``)."""
    m, h = stat.mean, stat.half_width
    if not math.isfinite(m):
        return "n/a"
    return f"{m:.{digits}f} ± {h:.{digits}f}" if math.isfinite(h) else f"{m:.{digits}f}"


def fmt_rate(stat: Rate) -> str:
    """A rate in per cent (``n/a`` without episodes)."""
    return f"{100 * stat.rate:.1f} %" if math.isfinite(stat.rate) else "n/a"


def scope_title(summary: Summary, scope: str) -> str:
    """A table's heading for the scope ``scope`` (``all``, ``group:<kind>`` or a mission)."""
    if scope == "all":
        full = [m for m in summary.missions if not is_cut_kind(summary.mission_kinds.get(m, ""))]
        count = len(full) if full else len(summary.missions)
        cut = len(summary.missions) - count
        return f"All missions ({count}" + (f"; the {cut} first-leg cuts excluded)" if cut else ")")
    if scope.startswith("group:"):
        kind = scope.removeprefix("group:")
        return f"{kind} missions ({len(summary.mission_groups[kind])})"
    return f"Mission `{scope}`"


def _fmt_score(sc: NormalisedScore) -> str:
    if not sc.available:
        return "n/a"
    h = sc.half_width
    return f"{sc.score:.2f} ± {h:.2f}" if math.isfinite(h) else f"{sc.score:.2f}"


def _fallback_note(summary: Summary) -> list[str]:
    """A sentence per (agent, setting) on the steps an agent fell back to another law."""
    labels = {s.name: s.label for s in summary.settings}
    notes = []
    for (agent, setting), d in summary.diagnostics.items():
        if "fallback_steps" in d:
            steps = d.get("steps", 0)
            share = f" ({100 * d['fallback_steps'] / steps:.2f} %)" if steps else ""
            notes.append(
                f"`{agent}` in {labels.get(setting, setting)}: {d['fallback_steps']} of "
                f"{steps} steps{share} outside (or within one grid step of the edge of) its "
                f"solved box, where it steered by the current-compensating law."
            )
    return notes


def score_table(summary: Summary, per_mission: bool = True) -> list[str]:
    """Markdown lines of the normalised scores, a table per score scope."""
    labels = {s.name: s.label for s in summary.settings}
    conf = int(round(100 * summary.confidence))
    blind, oracle = summary.reference, summary.oracle
    lines = [
        f"## Normalised score (0 = `{blind}`, 1 = `{oracle}`, the per-leg optimum)",
        "",
        f"score = (C_{blind} − C_agent) / (C_{blind} − C_{oracle}) in mission cost, paired "
        f"per episode; {conf} % interval by the delta method of the ratio estimator "
        f"(Welch–Satterthwaite t over missions); n/a where the interval of "
        f"C_{blind} − C_{oracle} reaches 0. `{oracle}` is the per-leg optimum (optimal "
        f"for each leg on its own, blind to the next waypoint), so an agent that sees the "
        f"next waypoint may score slightly above 1. A failed episode costs the failure "
        f"charge, so an agent that fails more often than `{blind}` scores below 0. The "
        f"scores rest on one fixed current placement per mission: the paired interval "
        f"holds for those fields, not over current fields.",
        "",
        *_fallback_note(summary),
        "",
    ]
    scopes = list(dict.fromkeys(sc.mission for sc in summary.scores))
    if not per_mission:
        scopes = [x for x in scopes if x == ORACLE_SCOPE or x == "all" or x.startswith("group:")]
    head = (f"| setting | agent | mission cost ({conf} % CI) | eq.-9 cost | all reached | "
            f"time limit | lost | C_{blind} − C_agent | C_{blind} − C_{oracle} | "
            f"score ({conf} % CI) |")  # fmt: skip
    for scope in scopes:
        title = scope_title(summary, scope) if scope != ORACLE_SCOPE else (
            f"The oracle's missions ({len(summary.agent_missions.get(oracle or '', []))} of "
            f"{len(summary.missions)})"
        )  # fmt: skip
        lines += [f"### {title}", "", head, "|" + "---|" * 10]
        for sc in summary.scores:
            if sc.mission == scope:
                lines.append(_score_row(sc, labels.get(sc.setting, sc.setting)))
        lines.append("")
    return lines


def _score_row(sc: NormalisedScore, label: str) -> str:
    def rate(r: Rate | None) -> str:
        return "n/a" if r is None else fmt_rate(r)

    mc = "n/a" if sc.mission_cost is None else fmt_ci(sc.mission_cost)
    return (
        f"| {label} | {sc.agent} | {mc} | {fmt_ci(sc.cost)} | {rate(sc.reached_all)} "
        f"| {rate(sc.truncated)} | {rate(sc.lost)} | {fmt_ci(sc.improvement)} "
        f"| {fmt_ci(sc.gap)} | {_fmt_score(sc)} |"
    )


#: ``scores.csv``'s columns.
SCORE_COLUMNS = ("setting", "mission", "agent", "blind", "oracle", "cost", "cost_half_width",
                 "improvement", "improvement_half_width", "gap", "gap_ci_low", "gap_ci_high",
                 "available", "score", "score_ci_low", "score_ci_high", "mission_cost",
                 "mission_cost_half_width", "reached_all", "truncated", "lost")  # fmt: skip


def scores_csv(summary: Summary) -> str:
    """The normalised scores, one row per (setting, scope, agent); blank where n/a."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SCORE_COLUMNS)
    for sc in summary.scores:
        score = [sc.score, sc.ci_low, sc.ci_high] if sc.available else ["", "", ""]
        row = [sc.setting, sc.mission, sc.agent, sc.blind, sc.oracle, sc.cost.mean,
               sc.cost.half_width, sc.improvement.mean, sc.improvement.half_width, sc.gap.mean,
               sc.gap.ci_low, sc.gap.ci_high, sc.available, *score,
               *_opt_interval(sc.mission_cost),
               *(math.nan if r is None else r.rate for r in (sc.reached_all, sc.truncated, sc.lost))]  # fmt: skip
        w.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return buf.getvalue()


def _opt_interval(x: Interval | None) -> tuple[float, float]:
    return (math.nan, math.nan) if x is None else (x.mean, x.half_width)
