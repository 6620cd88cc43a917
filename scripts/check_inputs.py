"""Bad-input catalogue: try several hundred bad (and a few valid) inputs across the
package's public surface and classify each outcome.

    python scripts/check_inputs.py              # everything (a few minutes on 2 cores)
    python scripts/check_inputs.py --only env   # cases whose area or name contains "env"
    python scripts/check_inputs.py --no-cli     # in-process cases only (seconds)

Areas: ``env-single`` / ``env-vector`` (actions, reset options, seeds, make arguments;
each failed reset is checked against a twin env), ``config-*`` (AUVConfig, HJBConfig,
memory caps, current strength), ``api-*`` (planning, world-frame HJB arguments, the
array coercion of actions and observations, pickling, render, ``AUV_GYM_DEBUG``),
``file-*`` (damaged HJB solutions and the cache over them, fields, legs,
missions, NetCDF), ``cli-*`` (every ``auv-gym`` subcommand in a subprocess, in an empty
sandbox folder, with the package copied to a temporary folder so that shipped data can
never be hurt; the real ``baselines/missions`` and ``baselines/models`` are also hashed
before and after; ``cli-race``: commands started together on one output folder). Classes: see :mod:`check_inputs_core`.

Writes ``<out>/results.csv`` (one row per input) and ``<out>/summary.json`` (counts per
class and per area), prints a one-screen summary, and exits 1 if any input is a defect.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
import shutil
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from check_inputs_core import (
    CLASSES,
    DEFECT,
    UNCLEAR,
    Case,
    Result,
    classify_call,
    classify_proc,
    run_proc,
    timed,
    tree_diff,
    tree_state,
)

REPO = Path(__file__).resolve().parent.parent
COMMAND = "python scripts/check_inputs.py"


def in_process_cases(work: Path) -> list[Case]:
    from check_inputs_api import api_cases
    from check_inputs_config import config_cases
    from check_inputs_env import action_cases
    from check_inputs_files import Fixtures
    from check_inputs_loaders import loader_cases
    from check_inputs_reset import reset_cases
    from check_inputs_sweep import sweep_process_cases

    return [
        *action_cases(),
        *reset_cases(),
        *config_cases(),
        *loader_cases(Fixtures(work / "files")),
        *api_cases(),
        *sweep_process_cases(),
    ]


def cli_cases(fixtures: Path) -> list[Case]:
    from check_inputs_cli import demo_cases, evaluate_cases, plan_cases, solve_cases
    from check_inputs_cli2 import figures_cases, top_cases, train_cases
    from check_inputs_cli3 import aggregate_cases, os_error_cases, score_cases, special_file_cases
    from check_inputs_sweep import sweep_cases

    return [
        *top_cases(), *evaluate_cases(fixtures), *demo_cases(fixtures), *plan_cases(), *solve_cases(),
        *train_cases(fixtures), *figures_cases(fixtures), *sweep_cases(), *aggregate_cases(),
        *special_file_cases(fixtures), *os_error_cases(fixtures), *score_cases(),
    ]  # fmt: skip


def selected(cases: Sequence[Case], only: Sequence[str]) -> list[Case]:
    if not only:
        return list(cases)
    return [c for c in cases if any(o in c.area or o in c.name for o in only)]


def run_in_process(cases: Sequence[Case]) -> list[Result]:
    """Run each case; what the library prints to stderr (cache notices) is kept aside."""
    out = []
    for c in cases:
        with contextlib.redirect_stderr(io.StringIO()):
            cls, detail, sec = timed(lambda c=c: classify_call(c))
        out.append(Result(c.area, c.name, c.expect, cls, detail, sec))
    return out


class CliRunner:
    """Runs CLI cases against a copy of the package in a temporary folder."""

    def __init__(self, work: Path) -> None:
        self.work = work
        self.copy = work / "pkg"
        for name in ("auv_gym", "baselines"):
            shutil.copytree(
                REPO / name, self.copy / name, ignore=shutil.ignore_patterns("*.egg-info")
            )
        self.pkg = self.copy / "baselines"
        self.env = {
            k: v
            for k, v in os.environ.items()
            if k not in ("AUV_GYM_DEBUG", "PYTHONPATH", "AUV_GYM_CACHE")
        }
        self.env.update(
            PYTHONPATH=str(self.copy), MPLCONFIGDIR=str(work / "mpl"), PYTHONDONTWRITEBYTECODE="1",
            OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", AUV_GYM_CACHE=str(work / "cache"),
        )  # fmt: skip

    def fixtures(self) -> Path:
        from check_inputs_cli2 import make_fixtures

        return make_fixtures(self.work / "fixtures", self.pkg, self.env).parent

    def run(self, index: int, case: Case) -> Result:
        sb = self.work / "sandbox" / f"{index:04d}"
        sb.mkdir(parents=True)
        values = {"sb": str(sb), "pkg": str(self.pkg)}
        if case.setup is not None:
            values.update(case.setup(sb))
        argv = [sys.executable, "-m", "baselines.cli"]
        for a in case.argv:
            for k, v in values.items():
                a = a.replace("{" + k + "}", v)
            argv.append(a)
        env = dict(self.env)
        for k, v in case.env:
            for name, value in values.items():
                v = v.replace("{" + name + "}", value)
            env[k] = v
        if case.area == "cli-solve":  # the cache is solve's output: watch it in the sandbox
            env["AUV_GYM_CACHE"] = str(sb / "cache")
        t0 = time.perf_counter()
        proc = run_proc(case, argv, sb, env, self.pkg)
        cls, detail = classify_proc(case, proc)
        return Result(case.area, case.name, case.expect, cls, detail, time.perf_counter() - t0,
                      {"argv": " ".join(argv[3:])})  # fmt: skip

    def run_all(self, cases: Sequence[Case], jobs: int) -> list[Result]:
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            return list(pool.map(self.run, range(len(cases)), cases))


def write_outputs(results: Sequence[Result], out: Path, wall: float) -> dict[str, object]:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "results.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["area", "name", "expected", "class", "detail", "seconds", "argv"])
        for r in results:
            w.writerow(
                [
                    r.area,
                    r.name,
                    r.expect,
                    r.cls,
                    r.detail,
                    f"{r.seconds:.3f}",
                    r.extra.get("argv", ""),
                ]
            )
    per_area: dict[str, dict[str, int]] = {}
    for r in results:
        per_area.setdefault(r.area, dict.fromkeys(CLASSES, 0))[r.cls] += 1
    counts = Counter(r.cls for r in results)
    bad = len(results) - counts["accepted-ok"]
    summary: dict[str, object] = {
        "command": COMMAND, "total": len(results), "per_class": {c: counts[c] for c in CLASSES},
        "bad_inputs": bad, "handled_clearly": counts["clear"], "per_area": per_area,
        "wall_time_s": round(wall, 1),
        "defects": [f"{r.area}: {r.name}: {r.detail}" for r in results if r.cls == DEFECT],
        "unclear": [f"{r.area}: {r.name}: {r.detail}" for r in results if r.cls == UNCLEAR],
    }  # fmt: skip
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def print_summary(summary: dict[str, object], out: Path) -> None:
    per_area = summary["per_area"]
    assert isinstance(per_area, dict)
    print(f"{'area':<16}" + "".join(f"{c:>12}" for c in CLASSES))
    for area, row in sorted(per_area.items()):
        print(f"{area:<16}" + "".join(f"{row[c]:>12}" for c in CLASSES))
    pc = summary["per_class"]
    assert isinstance(pc, dict)
    print(
        f"{'total':<16}"
        + "".join(f"{pc[c]:>12}" for c in CLASSES)
        + f"   ({summary['total']} inputs)"
    )
    for kind in ("defects", "unclear"):
        items = summary[kind]
        assert isinstance(items, list)
        print(f"\n{kind} ({len(items)}):")
        for line in items:
            print(f"  {line[:230]}")
    print(
        f"\n{summary['wall_time_s']} s; {out}/results.csv, {out}/summary.json; command: {COMMAND}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(REPO / "reports" / "check_inputs"), help="output folder")
    p.add_argument("--jobs", type=int, default=2, help="CLI subprocesses at once")
    p.add_argument(
        "--only", action="append", default=[], help="keep cases whose area or name contains this"
    )
    p.add_argument("--no-cli", action="store_true", help="skip the CLI cases")
    p.add_argument("--keep", action="store_true", help="keep the temporary folder (printed)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    shipped = [REPO / "baselines" / "missions", REPO / "baselines" / "models"]
    before = [tree_state(d) for d in shipped]
    work = Path(tempfile.mkdtemp(prefix="check_inputs_"))
    try:
        results = run_in_process(selected(in_process_cases(work), args.only))
        if not args.no_cli:
            runner = CliRunner(work)
            cases = selected(cli_cases(work / "no-fixtures"), args.only)
            if any(c.setup is not None for c in cases):  # build the shared fixtures
                cases = selected(cli_cases(runner.fixtures()), args.only)
            results += runner.run_all(cases, args.jobs)
            from check_inputs_races import race_cases  # concurrent CLI calls, one case each

            results += run_in_process(selected(race_cases(work / "races"), args.only))
    finally:
        if args.keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    for d, b in zip(shipped, before, strict=True):
        if diff := tree_diff(b, tree_state(d)):
            # any process writing there during the run counts (the CLI cases use a copy)
            name = f"real baselines/{d.name} unchanged during the run"
            results.append(Result("shipped", name, "accept", DEFECT, f"changed: {diff[:5]}"))
    summary = write_outputs(results, Path(args.out), time.perf_counter() - t0)
    print_summary(summary, Path(args.out))
    return 1 if summary["per_class"]["defect"] else 0  # type: ignore[index]


if __name__ == "__main__":
    sys.exit(main())
