"""The independent checks: the plan validator (`asymov validate`) with its own planar geometry, and
the proofs of the shipped examples' geometric claims (used by the tests, never by the planner).

Nothing here imports the planner's grounding, roadmaps, search, geometry, coal or OMPL: a bug in
the planner's checking path cannot hide in both (tests/test_validate.py inspects the imports).
"""
