"""The collision rule for carried objects (docs/scene-format.md, "Collision rule"), written once
for the planner (search, what it learns, post-processing): a carried object is held above the
objects stacked below the placement it was just taken from, and raised above those below the
placement it is put on next; it is not checked against them (the robot's body still is). Two
objects just taken from placements of one column are held one above the other. "Just taken" and
"put next" are each holder's own: the other robots' actions in between change nothing. The
independent validator implements the rule on its own (checker/validate.py).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping

from .model import Placement


def stacked_below(p: Placement, over: Placement) -> bool:
    """Whether an object at `p` is under an object held at `over`: same column, lower level."""
    return p.column == over.column and p.level < over.level


def held_apart(p: Placement, q: Placement) -> bool:
    """Whether two carried objects, each just taken from a placement (`p`, `q`: its holder has not
    moved since, or is in its first motion), pass one above the other: one column, two levels."""
    return stacked_below(p, q) or stacked_below(q, p)


def held_above(objects_at: Mapping[str, Placement], over: Iterable[Placement]) -> set[str]:
    """The objects (of {name: placement}) that a carried object held at the `over` placements
    passes above, and so does not collide with."""
    over = list(over)
    return {name for name, p in objects_at.items() if any(stacked_below(p, o) for o in over)}
