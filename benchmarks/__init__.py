"""Benchmarks and robustness harnesses, run from the repository root (``python -m ...``)."""
