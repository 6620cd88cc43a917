"""The catalogue's ``auv-gym`` inputs: every subcommand with bad arguments and bad files
(exit status 2, exactly one line on stderr naming the argument, no traceback, nothing
written, the shipped ``baselines/missions`` and ``baselines/models`` unchanged).

Most run in this process through ``baselines.cli.main`` (:func:`catalogue.runner.
run_in_process`). In a subprocess, against a copy of the package (``slow``): an output
in the shipped folders (``{pkg}``), a file-size limit, a FIFO, socket or device (a
regression would block or fill memory), and one refusal of each subcommand, run both
ways so that the two runners are compared on every run."""

from __future__ import annotations

import pytest

from catalogue.cases import FIXTURES, WORK, check, cli_cases, params
from catalogue.core import Case, classify_proc
from catalogue.runner import PackageCopy, make_fixtures, run_in_process


def needs_process(case: Case) -> bool:
    """Cases that only a separate process runs safely."""
    text = " ".join(case.argv)
    return (
        "{pkg}" in text
        or case.fsize is not None
        or case.area == "cli-special"
        or "/dev/zero" in text
        or "FIFO" in case.name
    )


CASES = cli_cases()
IN_PROCESS = [c for c in CASES if not needs_process(c)]
#: One refusal of each subcommand, also run in a subprocess.
SAMPLE = list({c.area: c for c in reversed(IN_PROCESS) if c.expect == "refuse"}.values())


@pytest.fixture(scope="session")
def cli_fixtures() -> None:
    if not FIXTURES.exists():
        make_fixtures(FIXTURES, WORK)


@pytest.fixture(scope="session")
def package_copy() -> PackageCopy:
    return PackageCopy(WORK)


@pytest.mark.parametrize("case", params(IN_PROCESS))
def test_cli_input(case: Case, request: pytest.FixtureRequest) -> None:
    if case.setup is not None:
        request.getfixturevalue("cli_fixtures")
    proc = run_in_process(case, WORK)
    check(case, *classify_proc(case, proc))


@pytest.mark.parametrize("case", params([c for c in CASES if needs_process(c)] + SAMPLE, slow=True))
def test_cli_input_in_a_subprocess(
    case: Case, request: pytest.FixtureRequest, package_copy: PackageCopy
) -> None:
    if case.setup is not None:
        request.getfixturevalue("cli_fixtures")
    proc = package_copy.run(case)
    check(case, *classify_proc(case, proc))
