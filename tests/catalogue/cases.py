"""The whole catalogue, gathered: library calls, ``auv-gym`` calls, and the cases that
need real concurrent processes (races, signals, hangs). Built at collection, against a
work folder of this process (:data:`WORK`, removed at exit); fixture files are written
only when a case runs."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

import pytest

from catalogue.core import ACCEPT, CLEAR, EITHER, OK, REFUSE, Case

#: This process's work folder (one per pytest worker).
WORK = Path(tempfile.mkdtemp(prefix="auv_gym_catalogue_"))
atexit.register(shutil.rmtree, WORK, ignore_errors=True)

#: The classes each expectation allows; ``unclear`` and ``defect`` fail every case.
ALLOWED = {REFUSE: (CLEAR,), ACCEPT: (OK,), EITHER: (CLEAR, OK)}


def library_cases() -> list[Case]:
    """In-process calls of the library: envs, configs, file loaders, the Python API."""
    from catalogue.api_cases import api_cases
    from catalogue.config_cases import config_cases
    from catalogue.env_cases import action_cases
    from catalogue.files import Fixtures
    from catalogue.loader_cases import loader_cases
    from catalogue.reset_cases import reset_cases

    files = Fixtures(Path(tempfile.mkdtemp(prefix="files_", dir=WORK)))  # one per build
    return [*action_cases(), *reset_cases(), *config_cases(), *loader_cases(files), *api_cases()]


FIXTURES = WORK / "fixtures"


def cli_cases() -> list[Case]:
    """``auv-gym`` calls; fixture files are read from :data:`FIXTURES` when they run."""
    from catalogue.cli_cases import demo_cases, evaluate_cases, plan_cases, solve_cases
    from catalogue.cli_os import aggregate_cases, os_error_cases, score_cases, special_file_cases
    from catalogue.cli_train import figures_cases, top_cases, train_cases
    from catalogue.sweep_cases import sweep_cases

    fx = FIXTURES
    return [
        *top_cases(), *evaluate_cases(fx), *demo_cases(fx), *plan_cases(), *solve_cases(),
        *train_cases(fx), *figures_cases(fx), *sweep_cases(), *aggregate_cases(),
        *special_file_cases(fx), *os_error_cases(fx), *score_cases(),
    ]  # fmt: skip


def process_cases() -> list[Case]:
    """Cases about processes themselves: concurrent commands, SIGKILL, hanging tasks."""
    from catalogue.race_cases import race_cases
    from catalogue.sweep_cases import sweep_process_cases

    return [*sweep_process_cases(), *race_cases(WORK / "races")]


def case_id(case: Case) -> str:
    return f"{case.area}: {case.name}"


def params(cases: list[Case], slow: bool = False) -> list[object]:
    marks = [pytest.mark.slow] if slow else []
    return [pytest.param(c, id=case_id(c), marks=marks) for c in cases]


def check(case: Case, cls: str, detail: str) -> None:
    """The case's outcome is the documented one (see :mod:`catalogue.core`)."""
    assert cls in ALLOWED[case.expect], f"{cls} (expected {case.expect}): {detail}"
