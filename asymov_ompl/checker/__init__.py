"""The independent checks: the plan validator (`asymov validate`) with its own planar geometry
and its own arm kinematics (arm.py), and the proofs of the shipped examples' geometric claims
(used by the tests, never by the planner).

Nothing here imports the planner's vocabulary derivation (vocabulary.py is the validator's own),
grounding, roadmaps, search, geometry, pinocchio or OMPL; coal
only in arm.py, as the narrow-phase test of two placed solids (the kinematics, the composition of
poses, the context rule and the sampling are the validator's own): a bug in the planner's
checking path cannot hide in both (tests/test_validate.py inspects the imports).
"""
