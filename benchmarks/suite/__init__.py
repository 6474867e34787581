"""The suite benchmark (``make bench-suite``): every OMPL.app problem of a folder, our
planner (to a certified path) against OMPL's planners with a Python checker (PyPI) and in
C++ (our runner of Debian's OMPL 1.5.2 + FCL), every returned path re-certified by our
check, each run a limited process of its own, the runs as tasks on Dask distributed.

Modules: ``spec`` (planner labels, one run's spec, the run order), ``ours`` and ``peer_py``
(the planners in Python), ``worker`` (one run in its process), ``isolate`` (that process
with limits: the Dask task), ``dispatch`` (LocalCluster, a cluster's address, or serial),
``record`` (a run's fields, strict JSON), ``stats`` (medians, intervals, ratios),
``summary`` (summary.md), ``outputs`` (logs, Planner Arena database, results, plot),
``cli`` (the command line).
"""
