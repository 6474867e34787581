"""Benchmark and robustness harness code, run from the repository root (``python -m ...``):
OMPL peers (a C++ runner of our own), OMPL's benchmark log format and the Planner Arena
database built from it, and the fuzz harness."""
