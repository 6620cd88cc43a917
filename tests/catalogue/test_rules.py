"""The bad-input catalogue's own rules: its classification of known good and known bad
outcomes, the twin check's power to see a changed env, and the CLI checks (exit status,
stderr lines, files written) run in this process and in a real subprocess."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from catalogue.cases import cli_cases, library_cases, process_cases
from catalogue.core import (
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
from catalogue.env_cases import make_single, make_vector, twin_check
from catalogue.runner import PackageCopy, call_main, run_in_process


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


def test_the_catalogue_is_large_and_its_names_unique() -> None:
    cases = [*library_cases(), *cli_cases(), *process_cases()]
    assert len(cases) >= 1400
    keys = [(c.area, c.name) for c in cases]
    assert len(set(keys)) == len(keys)
    assert {c.area.split("-")[0] for c in cases} == {"env", "config", "file", "cli", "api"}


_VALID_PLAN = ("plan", "--count", "1", "--method", "greedy", "--n", "3", "--out", "{sb}/m")


@pytest.mark.parametrize("subprocess", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_a_known_bad_cli_case_is_a_defect(tmp_path: Path, subprocess: bool) -> None:
    """A call that succeeds and writes files, where a refusal was expected, in this
    process and in a subprocess; a real refusal is clear both ways."""
    run = PackageCopy(tmp_path).run if subprocess else (lambda c: run_in_process(c, tmp_path))
    case = Case("cli-plan", "valid run taken for a bad one", REFUSE, ("--count",), argv=_VALID_PLAN)
    cls, detail = classify_proc(case, run(case))
    assert cls == DEFECT and "wrote" in detail
    bad = Case("cli-solve", "bad method", REFUSE, ("--method",), argv=("solve", "--method", "x"))
    assert classify_proc(bad, run(bad))[0] == CLEAR


def test_in_process_calls_report_what_a_process_would(monkeypatch: pytest.MonkeyPatch) -> None:
    """A crash is a traceback and status 1; a warning is a line on stderr; --help is 0."""
    import baselines.cli

    def crash(argv: object) -> None:
        warnings.warn("a stray warning", UserWarning, stacklevel=1)
        raise KeyError("boom")

    assert call_main(["--help"])[0] == 0
    monkeypatch.setattr(baselines.cli, "main", crash)
    rc, err = call_main(["solve"])
    assert rc == 1 and "Traceback" in err and "KeyError: 'boom'" in err
    assert "UserWarning: a stray warning" in err
    case = Case("cli-t", "c", REFUSE, ("--sigma",), argv=("solve",))
    assert classify_proc(case, Proc(rc, err, [], []))[0] == DEFECT
