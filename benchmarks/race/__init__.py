"""The SM-465 race (``make bench``): our planner against six OMPL planners on one task.

cli            python -m benchmarks.race: arguments, the runs, the outputs
common         the task (BenchProblem), run records, the certified re-check
ours           our planner on the task
ompl_planners  the PyPI OMPL planners on the task
worker         one run in its own process
summary        the table, declared as data (ROWS), and its statistics
plot           times.png and the written outputs
profile        python -m benchmarks.race.profile: where a run's time goes
"""
