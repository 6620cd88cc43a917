"""The bad-input catalogue runner (scripts/check_inputs.py): its classification of known
good and known bad outcomes, the twin check's power to see a changed env, the CLI
checks (exit status, stderr lines, files written) on real subprocesses, and a small
subset of the real catalogue."""

from __future__ import annotations

import csv
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))

import check_inputs as runner  # noqa: E402
from check_inputs_core import (  # noqa: E402
    ACCEPT,
    CLEAR,
    DEFECT,
    EITHER,
    OK,
    REFUSE,
    UNCLEAR,
    Case,
    Proc,
    Wrong,
    classify_call,
    classify_proc,
    tree_diff,
    tree_state,
)
from check_inputs_env import make_single, make_vector, twin_check  # noqa: E402


def _raise(exc: BaseException) -> object:
    def run() -> None:
        raise exc

    return run


def _warn() -> None:
    warnings.warn("overflow encountered", RuntimeWarning, stacklevel=1)


@pytest.mark.parametrize(
    ("expect", "run", "want"),
    [
        (REFUSE, _raise(ValueError("dt must be in (0, 10]; got 0")), CLEAR),
        (REFUSE, _raise(TypeError("dt must be a number")), CLEAR),
        (REFUSE, _raise(ValueError("must be in (0, 10]; got 0")), UNCLEAR),
        (REFUSE, _raise(KeyError("dt")), DEFECT),
        (REFUSE, _raise(ZeroDivisionError("dt")), DEFECT),
        (REFUSE, lambda: None, DEFECT),
        (REFUSE, _raise(Wrong("dt changed")), DEFECT),
        (ACCEPT, lambda: None, OK),
        (ACCEPT, _raise(ValueError("dt must be > 0")), DEFECT),
        (ACCEPT, _warn, DEFECT),
        (EITHER, lambda: None, OK),
        (EITHER, _raise(ValueError("dt refused")), CLEAR),
        (EITHER, _raise(OSError("dt")), DEFECT),
    ],
)
def test_in_process_outcomes_are_classified_by_the_rules(expect, run, want) -> None:
    case = Case("t", "case", expect, ("dt",), run)
    assert classify_call(case)[0] == want


def test_a_missing_file_error_counts_only_where_the_case_allows_it() -> None:
    run = _raise(FileNotFoundError("no file at x.npz"))
    assert classify_call(Case("t", "c", REFUSE, ("x.npz",), run))[0] == DEFECT
    allowed = Case("t", "c", REFUSE, ("x.npz",), run, errors=(ValueError, FileNotFoundError))
    assert classify_call(allowed)[0] == CLEAR


def _proc(rc: int | None, err: str, written=(), shipped=()) -> Proc:
    return Proc(rc, err, list(written), list(shipped))


@pytest.mark.parametrize(
    ("expect", "proc", "want"),
    [
        (REFUSE, _proc(2, "auv-gym solve: error: argument --sigma: bad\n"), CLEAR),
        (REFUSE, _proc(2, "auv-gym solve: error: something is wrong\n"), UNCLEAR),
        (REFUSE, _proc(2, "a warning --sigma\nauv-gym solve: error: --sigma\n"), DEFECT),
        (
            REFUSE,
            _proc(1, "Traceback (most recent call last):\n  ...\nValueError: --sigma\n"),
            DEFECT,
        ),
        (REFUSE, _proc(2, "auv-gym solve: error: --sigma\n", written=["+out/x.json"]), DEFECT),
        (REFUSE, _proc(2, "auv-gym solve: error: --sigma\n", shipped=["~manifest.json"]), DEFECT),
        (REFUSE, _proc(0, ""), DEFECT),
        (REFUSE, _proc(None, ""), DEFECT),
        (REFUSE, _proc(1, "auv-gym solve: error: --sigma\n"), DEFECT),
        (ACCEPT, _proc(0, "", written=["+cache/x.npz"]), OK),
        (ACCEPT, _proc(2, "auv-gym solve: error: --sigma\n"), DEFECT),
        (EITHER, _proc(0, "", written=["+report/costs.png"]), OK),
    ],
)
def test_cli_outcomes_are_classified_by_the_rules(expect, proc, want) -> None:
    case = Case("cli-t", "c", expect, ("--sigma",), argv=("solve",))
    assert classify_proc(case, proc)[0] == want


def test_tree_diff_sees_added_removed_and_changed_files(tmp_path: Path) -> None:
    (tmp_path / "a").write_text("1")
    (tmp_path / "b").write_text("2")
    before = tree_state(tmp_path)
    (tmp_path / "a").write_text("changed")
    (tmp_path / "b").unlink()
    (tmp_path / "d").mkdir()
    assert tree_diff(before, tree_state(tmp_path)) == ["+d", "-b", "~a"]
    assert tree_diff(before, before) == []


@pytest.mark.parametrize("vector", [False, True])
def test_twin_check_passes_twins_and_catches_a_changed_env(vector: bool) -> None:
    make = make_vector if vector else make_single
    act = np.zeros((3, 1)) if vector else np.zeros(1)
    a, b = make(), make()
    for e in (a, b):
        e.reset(seed=7)
    twin_check(a, b, act)  # identical twins pass
    a, b = make(), make()
    for e in (a, b):
        e.reset(seed=7)
    a.reset(options={"config": {"dt": 0.05}})  # what a half-committed failed reset does
    b.reset()
    with pytest.raises(Wrong):
        twin_check(a, b, act)


def test_twin_check_catches_a_consumed_generator() -> None:
    a, b = make_single(), make_single()
    for e in (a, b):
        e.reset(seed=7)
    a.unwrapped.np_random.standard_normal()  # a failed reset that drew from the generator
    with pytest.raises(Wrong):
        twin_check(a, b, np.zeros(1))


def test_the_catalogue_is_large_and_its_names_unique(tmp_path: Path) -> None:
    cases = [*runner.in_process_cases(tmp_path), *runner.cli_cases(tmp_path)]
    assert len(cases) >= 330
    keys = [(c.area, c.name) for c in cases]
    assert len(set(keys)) == len(keys)
    assert {c.area.split("-")[0] for c in cases} == {"env", "config", "file", "cli", "api"}


def test_a_subset_runs_and_writes_its_report(tmp_path: Path, capsys) -> None:
    out = tmp_path / "report"
    rc = runner.main(["--out", str(out), "--only", "reset seed", "--only", "--method foo"])
    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == summary["total"] >= 20
    assert summary["per_class"][DEFECT] == 0 and rc == 0
    by_name = {(r["area"], r["name"]): r["class"] for r in rows}
    assert by_name[("cli-solve", "--method foo")] == CLEAR
    assert by_name[("env-vector", "reset seed list with -1")] == CLEAR
    assert "command: python scripts/check_inputs.py" in capsys.readouterr().out


def test_a_known_bad_cli_case_is_a_defect(tmp_path: Path) -> None:
    """A call that succeeds and writes files, where a refusal was expected."""
    cli = runner.CliRunner(tmp_path)
    case = Case("cli-plan", "valid run taken for a bad one", REFUSE, ("--count",),
                argv=("plan", "--count", "1", "--method", "greedy", "--n", "3", "--out", "{sb}/m"))  # fmt: skip
    res = cli.run(0, case)
    assert res.cls == DEFECT and "wrote" in res.detail
    ok = cli.run(
        1, Case("cli-solve", "bad method", REFUSE, ("--method",), argv=("solve", "--method", "x"))
    )
    assert ok.cls == CLEAR
