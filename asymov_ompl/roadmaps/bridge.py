"""Expansion where a failed motion needs it: a path between the mover and its target found in the
motion's own context by a single-query planner (OMPL's RRTConnect; RRT on a one-way space, whose
trees cannot be joined end to end), then added to the roadmap (issue 14, part 2).

A roadmap grown uniformly (or by PRM's bounces from poorly connected milestones) adds samples
everywhere; the narrow passage a motion fails in (a corridor between a stack and a wall, made
narrower by the objects there now) gets few of them. A tree grown from the mover to its target,
checked against the world as the motion sees it, goes where the motion has to. Determinism: the
planner stops after a number of iterations (its termination condition is asked once each), never
on time, and draws from OMPL's seeded generator.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .roadmap import Roadmap


def bridge(roadmap: Roadmap, valid: Callable[..., bool], start: Sequence[float], goal: Sequence[float],
           iterations: int) -> list[int] | None:
    """A path from `start` to `goal` valid for `valid(*q)` (the mover in its context: the static
    world and the bodies it avoids), added to `roadmap` as milestones joined in order; its node
    ids, or None when none was found within `iterations`."""
    space = roadmap.space
    if not (valid(*start) and valid(*goal)):
        # an end in contact with the context (the mover parked closer to a body than the margin
        # the check adds): no planner can leave it, and OMPL's would say so in an error message
        return None
    asked = [0]

    def stop() -> bool:
        asked[0] += 1
        return asked[0] > iterations

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_ERROR)  # the planner's range, "no solution found": expected here
    si = space.space_information(valid, roadmap.resolution)
    si.setup()
    planner = og.RRTConnect(si) if space.symmetric else og.RRT(si)
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(space.to_state(start), space.to_state(goal))
    planner.setProblemDefinition(pdef)
    try:
        planner.setup()
        planner.solve(ob.PlannerTerminationCondition(stop))
        if not pdef.hasExactSolution():
            return None
        states = [space.from_state(s) for s in pdef.getSolutionPath().getStates()]
    finally:
        ou.setLogLevel(level)
        planner.clear()
    states[0], states[-1] = tuple(start), tuple(goal)
    return roadmap.add_path(states)
