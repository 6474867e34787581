"""Atomic file output: write to a temporary file in the destination folder, then rename.

A temporary file is named ``.<dest name>.<pid>-<random>.tmp`` (the writing process's id):
an interrupted write (Ctrl-C, SIGTERM, an exception) removes it, and one left by a killed
process (SIGKILL, power loss) is removed by the next write into that folder once its
process has gone (``remove_stale_temporaries``). Files of the earlier pattern without a
process id (``.<dest name>.<random>.tmp``) are removed when older than
``LEGACY_STALE_S``. Nothing else in a folder is ever touched.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "LEGACY_STALE_S",
    "atomic_path",
    "is_temporary_name",
    "remove_stale_temporaries",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: our temporary names: ``.<dest>.<pid>-<8 random>.tmp``, or the earlier ``.<dest>.<8 random>.tmp``
_TEMPORARY = re.compile(r"\.(?P<dest>.+)\.(?:(?P<pid>[0-9]+)-)?[a-z0-9_]{8}\.tmp")
#: age (s) past which a temporary file without a process id counts as abandoned
LEGACY_STALE_S = 3600.0
#: folders this process has cleaned already (resolved paths)
_cleaned: set[Path] = set()


def is_temporary_name(name: str) -> bool:
    """True when ``name`` is one of our atomic-write temporary file names."""
    return _TEMPORARY.fullmatch(name) is not None


def _process_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # none (or not a process id at all)
        return False
    except PermissionError:  # another user's
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Delete the temporary files our atomic writes left in ``folder`` (not its sub-folders)
    whose process is no longer running (earlier pattern: older than ``LEGACY_STALE_S``);
    returns the removed paths. Anything that does not match our pattern is kept."""
    folder = Path(folder)
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        m = _TEMPORARY.fullmatch(entry.name)
        if m is None:
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            pid = m.group("pid")
            stale = (
                not _process_alive(int(pid))
                if pid is not None
                else now - entry.stat(follow_symlinks=False).st_mtime > LEGACY_STALE_S
            )
            if stale:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:  # gone meanwhile, or not ours to delete
            continue
    return removed


def _clean_once(folder: Path) -> None:
    key = folder.resolve()
    if key not in _cleaned:
        _cleaned.add(key)
        remove_stale_temporaries(folder)


@contextlib.contextmanager
def atomic_path(dest: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``dest``; on success rename it onto ``dest``.

    On an exception (KeyboardInterrupt and SystemExit too) the temporary file is removed
    and ``dest`` is left untouched. The first write of a process into a folder removes
    the stale temporaries there (``remove_stale_temporaries``).
    """
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    _clean_once(dest.parent)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{dest.name}.{os.getpid()}-", suffix=".tmp", dir=dest.parent
    )
    tmp_path = Path(tmp)
    try:
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; outputs are ordinary files
        yield tmp_path
        os.replace(tmp_path, dest)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_text_atomic(dest: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``dest`` atomically (UTF-8)."""
    with atomic_path(dest) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_bytes_atomic(dest: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``dest`` atomically."""
    with atomic_path(dest) as tmp:
        tmp.write_bytes(data)
