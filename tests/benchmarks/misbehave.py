"""A command that misbehaves on request, for testing the fuzz harness: ``main([what])``."""

from __future__ import annotations

import ctypes
import os
import sys
import time


def main(argv: list[str]) -> int:
    """Do ``argv[0]``: ok, located, unlocated, two-lines, echo, traceback, segfault, abort,
    hang, memory (allocate 3 GiB), rss (touch 300 MiB), exit3."""
    what = argv[0]
    if what == "ok":
        print("fine")
        return 0
    if what in ("located", "echo"):
        if what == "echo":
            print("ECHO: 1, 2", file=sys.stderr)
        print("error: f.scad:3:4: bad value", file=sys.stderr)
        return 2
    if what == "unlocated":
        print("error: f.scad: bad value", file=sys.stderr)
        return 2
    if what == "two-lines":
        print("usage: x\nerror: bad", file=sys.stderr)
        return 2
    if what == "traceback":
        raise ValueError("boom")
    if what == "segfault":
        ctypes.string_at(0)
    if what == "abort":
        os.abort()
    if what == "hang":
        time.sleep(60)
    if what == "memory":
        block = bytearray(3 << 30)
        return len(block)
    if what == "rss":
        block = bytearray(300 << 20)
        block[::4096] = b"x" * len(block[::4096])
        return 0
    return 3


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
