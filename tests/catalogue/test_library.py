"""The catalogue's library inputs: env actions and reset options (single and vector,
each failed reset checked against a twin), every ``AUVConfig`` / ``HJBConfig`` field,
every file loader under damage, and the Python API (see :mod:`catalogue.core` for the
classes of outcome; ``unclear`` and ``defect`` fail)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

from catalogue.cases import check, library_cases, params
from catalogue.core import Case, classify_call
from catalogue.runner import isolated


@pytest.mark.parametrize("case", params(library_cases()))
def test_library_input(case: Case, tmp_path: Path) -> None:
    """What the library prints to stderr (cache notices) is kept aside."""
    with isolated(tmp_path, {"AUV_GYM_DEBUG": None}), contextlib.redirect_stderr(io.StringIO()):
        cls, detail = classify_call(case)
    check(case, cls, detail)
