"""`asymov bench`: run a suite of instances over many seeds and compare with the paper (docs/bench.md).

suite.py (the suite file) -> runner.py (one run: a planner process) -> executors.py (many runs, here
or on a cluster) -> report.py (summary, JSON, CSV, OMPL logs) -> guard.py (`--check` a baseline).
"""
