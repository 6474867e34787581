"""Leaving a worker process at once: ``hard_exit(main())`` in a worker's ``__main__``."""

from __future__ import annotations

import os
import sys
from typing import NoReturn


def hard_exit(code: int) -> NoReturn:
    """Flush stdout and stderr, then end the process with ``code`` without running the
    interpreter's shutdown (``os._exit``): a planner library's threads or atexit hooks
    cannot hang or crash a finished run, whose result file is already written."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
