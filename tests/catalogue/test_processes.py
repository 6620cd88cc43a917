"""The catalogue's process cases (slow): ``auv-gym`` commands started together on one
output (one writes, the others are refused in one line), sweeps whose tasks hang (killed
at their time limit), a SIGKILLed sweep driver (no orphans) and a SIGKILLed training
sweep (resumed from its checkpoint)."""

from __future__ import annotations

import pytest

from catalogue.cases import check, params, process_cases
from catalogue.core import Case, classify_call


@pytest.mark.parametrize("case", params(process_cases(), slow=True))
def test_process_case(case: Case) -> None:
    cls, detail = classify_call(case)
    check(case, cls, detail)
