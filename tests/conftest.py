"""Fixtures shared by the test files."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from auv_gym.benchmark import informative_suite as isuite
from auv_gym.benchmark import suite as suite_mod
from auv_gym.benchmark.suite import canonical_sha256


def _clear_suite_caches() -> None:
    for load in (suite_mod.load_suite, suite_mod.load_references,
                 isuite.load_informative_suite, isuite.load_informative_references):  # fmt: skip
        load.cache_clear()


@pytest.fixture
def suite_data(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A copy of the benchmark's package data (``waypoint-v1/``, ``informative-v2/``) that
    both suites' loaders read instead, their caches cleared before and after: the place to
    tamper with a shipped suite definition or reference."""
    dest = tmp_path / "suite"
    shutil.copytree(suite_mod.DATA_DIR, dest)
    monkeypatch.setattr(suite_mod, "DATA_DIR", dest)
    monkeypatch.setattr(isuite, "DATA_DIR", dest)
    _clear_suite_caches()
    yield dest
    _clear_suite_caches()


def _edit_json(path: Path, change: Callable[[Any], None], rehash: bool = False) -> None:
    content = json.loads(path.read_text(encoding="utf-8"))
    change(content)
    if rehash:
        content["sha256"] = canonical_sha256(content)
    path.write_text(json.dumps(content), encoding="utf-8")


@pytest.fixture
def edit_json() -> Callable[..., None]:
    """``edit_json(path, change, rehash=False)``: ``change(content)`` applied in place to
    the JSON file at ``path``; ``rehash`` recomputes its ``sha256`` (a consistent edit)."""
    return _edit_json
