"""Atomic writes: all or nothing, with ordinary file permissions; stale temporaries of
killed writers are removed by the next write into their folder."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from geometry.formats.atomic import (
    LEGACY_STALE_S,
    atomic_path,
    is_temporary_name,
    remove_stale_temporaries,
    write_text_atomic,
)


def test_write_replaces_and_leaves_no_temporary(tmp_path: Path) -> None:
    dest = tmp_path / "out" / "a.txt"
    write_text_atomic(dest, "one")
    write_text_atomic(dest, "two")
    assert dest.read_text() == "two"
    assert [p.name for p in dest.parent.iterdir()] == ["a.txt"]


def test_failure_keeps_the_old_file(tmp_path: Path) -> None:
    dest = tmp_path / "a.txt"
    dest.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(dest) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert dest.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_permissions_follow_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        dest = tmp_path / "a.txt"
        write_text_atomic(dest, "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(dest.stat().st_mode) == 0o644


def test_an_interrupt_removes_the_temporary(tmp_path: Path) -> None:
    dest = tmp_path / "a.txt"
    with pytest.raises(KeyboardInterrupt), atomic_path(dest) as tmp:
        tmp.write_text("half")
        assert is_temporary_name(tmp.name) and f".{os.getpid()}-" in tmp.name
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporaries_of_gone_processes_are_removed(tmp_path: Path) -> None:
    """Only our pattern, only when its process has gone (earlier pattern: when old);
    everything else stays."""
    dead, alive = _dead_pid(), os.getppid()
    stale = [f".animation.mp4.{dead}-abc_1234.tmp", ".kinematics.png.x9y8z7w6.tmp"]
    kept = [
        f".animation.mp4.{alive}-abc_1234.tmp",  # its writer is still running
        f".path.csv.{os.getpid()}-qwertyui.tmp",  # ours
        ".path.csv.abcdefgh.tmp",  # earlier pattern, recent
        ".path.csv.tmp",
        "notes.tmp",
        f"animation.mp4.{dead}-abc_1234.tmp",  # no leading dot
        f".animation.mp4.{dead}-abc_1234.tmp.bak",
        "path.csv",
    ]
    for name in stale + kept:
        (tmp_path / name).write_text("")
    hour_ago = time.time() - LEGACY_STALE_S - 60
    os.utime(tmp_path / stale[1], (hour_ago, hour_ago))
    (tmp_path / f".sub.{dead}-abcdefgh.tmp").mkdir()  # a folder: not ours
    kept.append(f".sub.{dead}-abcdefgh.tmp")
    removed = remove_stale_temporaries(tmp_path)
    assert sorted(p.name for p in removed) == sorted(stale)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept)
    assert remove_stale_temporaries(tmp_path / "missing") == []


def test_the_first_write_into_a_folder_cleans_it(tmp_path: Path) -> None:
    leftover = tmp_path / f".plan.json.{_dead_pid()}-abcdefgh.tmp"
    leftover.write_text("")
    write_text_atomic(tmp_path / "plan.json", "{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]
