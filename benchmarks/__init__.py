"""Benchmark harness code: OMPL peers (a C++ runner of our own), OMPL's benchmark log
format and the Planner Arena database built from it."""
