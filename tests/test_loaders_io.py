"""auv_gym.io: temporary files of killed writers do not accumulate; NpzArchive checks
headers before it reads."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from auv_gym.files import host_tag as _host_tag
from auv_gym.io import (
    STALE_TEMP_SECONDS,
    remove_stale_temp_files,
    write_atomic,
    write_text_atomic,
)
from auv_gym.npz_archive import ArchiveError, NpzArchive

_WRITER = textwrap.dedent(
    """
    import sys, time
    from auv_gym.io import write_atomic

    def write(fh):
        fh.write(b"x" * 100_000)
        fh.flush()
        print("writing", flush=True)
        time.sleep(600)  # killed here, before the rename

    write_atomic(sys.argv[1], write)
    """
)


def _killed_writer(target: Path) -> Path:
    """Run a writer in a subprocess, SIGKILL it mid-write; return the temp file it left."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(target)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    left = [p for p in target.parent.iterdir() if p.name.endswith(".tmp")]
    assert len(left) == 1 and f"-{proc.pid}." in left[0].name  # the writer's pid in the name
    assert left[0].stat().st_size == 100_000
    return left[0]


@pytest.mark.skipif(os.name != "posix", reason="SIGKILL and pid checks are POSIX")
def test_the_next_write_removes_the_temp_file_of_a_writer_killed_mid_write(tmp_path: Path) -> None:
    orphan = _killed_writer(tmp_path / "model.zip")
    assert not (tmp_path / "model.zip").exists()
    write_text_atomic(tmp_path / "other.json", "{}")  # any later write into the folder
    assert not orphan.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.json"]
    # Repeated kills do not accumulate either.
    for k in range(2):
        _killed_writer(tmp_path / "model.zip")
        if k:  # the killed write left the previous complete file in place
            assert (tmp_path / "model.zip").read_text() == "done"
        write_text_atomic(tmp_path / "model.zip", "done")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip", "other.json"]
    assert (tmp_path / "model.zip").read_text() == "done"


def test_only_stale_temp_files_of_the_exact_pattern_are_removed(tmp_path: Path) -> None:
    host = _host_tag()
    me = os.getpid()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    dead_pid = int(dead.stdout)
    names = {
        "live writer, fresh": (f".a.npz.{host}-{me}.abcd_123.tmp", False),
        "live writer, old": (f".a.npz.{host}-{me}.abcd_124.tmp", True),
        "dead writer, fresh": (f".a.npz.{host}-{dead_pid}.abcd_125.tmp", os.name == "posix"),
        "other host, fresh": (f".a.npz.elsewhere-{dead_pid}.abcd_126.tmp", False),
        "other host, old": (f".a.npz.elsewhere-{dead_pid}.abcd_127.tmp", True),
        "legacy mkstemp name": (".a.npz.abcd_128.tmp", False),
        "user file": ("notes.tmp", False),
        "no random part": (f".a.npz.{host}-{dead_pid}.tmp", False),
    }
    old = time.time() - STALE_TEMP_SECONDS - 60
    for label, (name, _) in names.items():
        (tmp_path / name).write_text(label)
        if label.endswith(", old") or label in ("legacy mkstemp name", "user file"):
            os.utime(tmp_path / name, (old, old))
    removed = {p.name for p in remove_stale_temp_files(tmp_path)}
    expected = {name for name, gone in names.values() if gone}
    assert removed == expected
    assert {p.name for p in tmp_path.iterdir()} == {n for n, _ in names.values()} - expected


def test_a_failed_write_leaves_the_old_file_and_no_temp_file(tmp_path: Path) -> None:
    target = tmp_path / "f.txt"
    write_text_atomic(target, "old")

    def fail(fh: object) -> None:
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        write_atomic(target, fail)
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["f.txt"]


def test_npz_archive_checks_the_header_before_reading(tmp_path: Path) -> None:
    path = tmp_path / "a.npz"
    np.savez_compressed(path, x=np.arange(6.0).reshape(2, 3), s=np.array("text"))
    with NpzArchive(path) as archive:
        assert sorted(archive.names) == ["s", "x"]
        head = archive.header("x")
        assert head.shape == (2, 3) and head.dtype == np.float64 and head.size == 6
        np.testing.assert_array_equal(archive.read("x"), np.arange(6.0).reshape(2, 3))
        assert archive.read_text("s") == "text"
        for kwargs, match in (
            ({"shape": (3, 2)}, r"must have shape \(3, 2\)"),
            ({"ndim": 1}, "must be 1-D"),
            ({"kinds": "iu"}, "expected kind"),
            ({"max_size": 5}, "at most 5"),
        ):
            with pytest.raises(ArchiveError, match=match):
                archive.read("x", **kwargs)
        with pytest.raises(ArchiveError, match="missing member 'y'"):
            archive.read("y")
        with pytest.raises(ArchiveError, match="not a string"):
            archive.read_text("x")
    with pytest.raises(FileNotFoundError):
        NpzArchive(tmp_path / "missing.npz")
    (tmp_path / "b.npz").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(ArchiveError, match="not a readable zip archive"):
        NpzArchive(tmp_path / "b.npz")
