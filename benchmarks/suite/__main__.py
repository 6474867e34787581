"""``python -m benchmarks.suite``: the suite benchmark (``benchmarks.suite.cli``)."""

from benchmarks.suite.cli import main

raise SystemExit(main())
