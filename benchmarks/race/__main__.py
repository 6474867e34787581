"""``python -m benchmarks.race``: our planner against OMPL's on the SM-465
(``benchmarks.race.cli``)."""

from benchmarks.race.cli import main

raise SystemExit(main())
