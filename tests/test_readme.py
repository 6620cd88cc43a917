"""The README runs as written: every ```python block, each on its own in a fresh interpreter
(a reader copies one block, not the file); its test command is the one .ci/run runs; and it
stays a guide of at most 250 lines."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_LINES = 250

_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```\s*$", re.MULTILINE | re.DOTALL)


def blocks(text: str, language: str) -> list[str]:
    """The fenced code blocks of ``text`` in ``language``, in order."""
    return [body for lang, body in _FENCE.findall(text) if lang == language]


def test_the_block_finder_sees_every_fence() -> None:
    text = "a\n```python\nx = 1\n```\n```bash\nls\n```\n```python\ny = 2\nz = 3\n```\n"
    assert blocks(text, "python") == ["x = 1\n", "y = 2\nz = 3\n"]
    assert blocks(text, "bash") == ["ls\n"]


PYTHON_BLOCKS = blocks(README.read_text(encoding="utf-8"), "python")


def test_the_readme_is_a_short_guide_with_python_examples() -> None:
    assert len(README.read_text(encoding="utf-8").splitlines()) <= MAX_LINES
    assert len(PYTHON_BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)))
def test_each_python_block_runs_as_written(index: int, tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "AUV_GYM_CACHE": str(tmp_path / "cache"),
           "MPLBACKEND": "Agg"}  # fmt: skip
    proc = subprocess.run(
        [sys.executable, "-c", PYTHON_BLOCKS[index]], cwd=tmp_path, env=env,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, (
        f"block {index + 1}:\n{PYTHON_BLOCKS[index]}\n{proc.stderr[-3000:]}"
    )


def test_the_readme_test_command_is_what_ci_runs() -> None:
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    command = ci[ci.index("# --- the README's test command, verbatim ---") + 1]
    first = blocks(README.read_text(encoding="utf-8"), "bash")[0]
    assert command in first.splitlines()
    assert "pytest" in command and command.startswith("python3 -m venv .venv")
