"""Fixtures shared by the test files."""

from __future__ import annotations

import json
import os
import shutil
import time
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


# -- opt-in CPU accounting: AUV_GYM_TEST_CPU=FILE appends "nodeid,cpu_s,children_cpu_s,wall_s"
# per test (setup + call + teardown), so the costly tests can be found on a loaded machine,
# where wall-clock durations mostly measure the load.
_CPU_LOG = os.environ.get("AUV_GYM_TEST_CPU")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    if not _CPU_LOG:
        yield
        return
    import resource  # POSIX only, and only when asked for

    t0 = time.perf_counter()
    s0, c0 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    yield
    s1, c1 = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    own = s1.ru_utime + s1.ru_stime - s0.ru_utime - s0.ru_stime
    kids = c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime
    with open(_CPU_LOG, "a", encoding="utf-8") as f:
        f.write(f'"{item.nodeid}",{own:.2f},{kids:.2f},{time.perf_counter() - t0:.2f}\n')
