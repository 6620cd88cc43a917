"""The AUVInformative scripts refuse bad input with one line on stderr and exit 2, before
any work, and never overwrite a result without --force."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "scripts"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    ("script", "argv"),
    [
        ("eval_informative", ["--episodes", "1"]),
        ("bench_informative", ["--num-envs", "0"]),
        ("hash_informative", ["--steps", "0"]),
        ("figure_informative", ["--results", "/nonexistent/x.json", "--out", "/nonexistent/y.png"]),
    ],
)
def test_bad_input_is_one_line_and_exit_2(script, argv, capsys):
    assert load(script).main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and err.startswith(script)


@pytest.mark.parametrize("script", ["eval_informative", "figure_informative"])
def test_existing_output_is_refused_without_force(script, tmp_path, capsys):
    out = tmp_path / "old"
    out.write_text("keep")
    assert load(script).main(["--out", str(out)]) == 2
    assert out.read_text() == "keep"
    assert "--force" in capsys.readouterr().err
