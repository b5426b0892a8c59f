"""The geometry oracle of the search (search/oracle.py) on OMPL roadmaps and coal: geometric
instantiations and validation of actions in their context (layer.py), and what failed validations
prove about the relaxed problem, handed to the task planner (knowledge.py).
"""
