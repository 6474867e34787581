"""Our fuzz harness: seeded mutations of every input kind, each run isolated with time and
memory limits, classified (``outcome.OUTCOMES``) and tabulated.

``python -m benchmarks.fuzz [--kind scad] [--n 10000] [--seed 1]`` (``make fuzz``) runs a
campaign and writes ``table.md`` and ``results.json``; the test suite runs a short seeded
sample. Modules: ``process`` (isolated runs), ``outcome`` (classification), ``kinds``
(input kinds: a mutator and a command each), ``scad`` (the ``.scad`` kind), ``registry``
(every kind by name), ``campaign`` (running and reporting).
"""
