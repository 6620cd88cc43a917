"""auv_gym.files: regular files only, exclusive locks, folder replacement."""

from __future__ import annotations

import errno
import os
import socket
import threading
from pathlib import Path
from typing import Any

import pytest

from auv_gym.files import (
    LockedError,
    SpecialFileError,
    exclusive_lock,
    lock_path,
    read_bytes,
    read_text,
    replace_dir,
    set_aside,
)


def _within(seconds: float, fn: Any) -> Any:
    """``fn()`` in a daemon thread; fails (instead of hanging) if it has not returned."""
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # handed to the test
            box["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"still blocked after {seconds} s"
    if "error" in box:
        raise box["error"]
    return box.get("value")


def test_only_regular_files_are_read_and_the_rest_named_at_once(tmp_path: Path) -> None:
    (tmp_path / "ok.txt").write_text("héllo")
    assert read_text(tmp_path / "ok.txt") == "héllo"
    os.mkfifo(tmp_path / "pipe")
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(tmp_path / "sock"))
    (tmp_path / "link").symlink_to(tmp_path / "pipe")
    for name, kind in (("pipe", "FIFO"), ("sock", "socket"), ("link", "FIFO")):
        with pytest.raises(SpecialFileError, match=rf"{name} is a.*{kind}"):
            _within(10, lambda name=name: read_bytes(tmp_path / name))
    with pytest.raises(SpecialFileError, match="character device"):
        _within(10, lambda: read_bytes("/dev/zero"))  # would never end if read
    with pytest.raises(IsADirectoryError):
        read_bytes(tmp_path)
    with pytest.raises(FileNotFoundError):
        read_bytes(tmp_path / "missing")
    (tmp_path / "bad.txt").write_bytes(b"\xff\xfe")
    with pytest.raises(ValueError, match=r"bad\.txt is not UTF-8"):
        read_text(tmp_path / "bad.txt")
    with pytest.raises(ValueError, match="at most 2 expected"):
        read_bytes(tmp_path / "ok.txt", max_bytes=2)


def test_a_lock_is_refused_while_held_waited_for_and_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "new" / "deeper" / "summary.json"
    with exclusive_lock(target) as lock:
        assert lock == lock_path(target) and f"pid {os.getpid()}" in lock.read_text()
        with pytest.raises(LockedError, match=f"pid {os.getpid()}") as exc:
            with exclusive_lock(target, wait=False):
                pass
        assert exc.value.errno is None and isinstance(exc.value, OSError)
        order: list[str] = []

        def waiter() -> None:
            with exclusive_lock(target):
                order.append("second")

        t = threading.Thread(target=waiter)
        t.start()
        t.join(0.5)
        assert t.is_alive() and order == []  # it waits for the holder
        order.append("first")
    t.join(30)
    assert order == ["first", "second"] and not lock_path(target).exists()
    with exclusive_lock(tmp_path / "made" / "here" / "x.json"):
        assert (tmp_path / "made" / "here").is_dir()
    assert not (tmp_path / "made").exists()  # the lock file and the folders it made are gone


def test_replace_dir_keeps_the_old_contents_until_the_new_are_complete(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    out.mkdir()
    for name, text in (("a.md", "old a"), ("gone.png", "old figure"), ("mine.txt", "user")):
        (out / name).write_text(text)
    owned = lambda name: name.endswith((".md", ".png"))  # noqa: E731

    def failing(stage: Path) -> None:
        (stage / "a.md").write_text("new a")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with pytest.raises(OSError, match="No space left"):
        replace_dir(out, failing, owned=owned)
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "a.md": "old a", "gone.png": "old figure", "mine.txt": "user"}  # fmt: skip

    def build(stage: Path) -> int:
        (stage / "a.md").write_text("new a")
        (stage / "b.md").write_text("new b")
        return 7

    assert replace_dir(out, build, owned=owned) == 7
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "a.md": "new a", "b.md": "new b", "mine.txt": "user"}  # fmt: skip
    fresh = tmp_path / "fresh"
    with pytest.raises(OSError):
        replace_dir(fresh, failing)
    assert not fresh.exists()  # a folder it made is removed again


def test_set_aside_puts_the_old_entries_back_when_the_block_fails(tmp_path: Path) -> None:
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "model.zip").write_text("old model")
    (tmp_path / "run" / ".x.lock").write_text("kept in place")
    with pytest.raises(KeyboardInterrupt):
        with set_aside(tmp_path / "run", lambda name: True):
            assert sorted(p.name for p in (tmp_path / "run").iterdir() if not p.name.startswith(
                ".stage")) == [".x.lock"]  # fmt: skip
            (tmp_path / "run" / "model.zip").write_text("half a new model")
            (tmp_path / "run" / "new.json").write_text("{}")
            raise KeyboardInterrupt
    assert {p.name: p.read_text() for p in (tmp_path / "run").iterdir()} == {
        "model.zip": "old model", ".x.lock": "kept in place"}  # fmt: skip
    with set_aside(tmp_path / "run", lambda name: name == "model.zip"):
        (tmp_path / "run" / "model.zip").write_text("new model")
    assert {p.name: p.read_text() for p in (tmp_path / "run").iterdir()} == {
        "model.zip": "new model", ".x.lock": "kept in place"}  # fmt: skip
