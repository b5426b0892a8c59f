"""What a ground action does to the geometry, read from its `on` effects (paper section 3.2).

- Motion: an entity stays active and changes position within one roadmap (transit, transfer).
- Compose: a robot and an object disappear, their composition appears (taking an object).
- Decompose: the reverse (putting it down).
- None: a purely symbolic action (no `on` in its effects).
Any other pattern of `on` effects has no geometric meaning here and is reported as a domain error.
"""
from __future__ import annotations

from dataclasses import dataclass

from .grounding import GroundAction
from .vocabulary import Vocabulary


@dataclass(frozen=True)
class Motion:
    entity: str  # PDDL name of the robot or composed robot
    start: str  # position it leaves
    goal: str  # position it reaches
    roadmap: str  # 'ti' | 'ta'


@dataclass(frozen=True)
class Compose:
    composite: str
    robot: str
    obj: str
    robot_pos: str
    obj_pos: str
    composite_pos: str


@dataclass(frozen=True)
class Decompose:
    composite: str
    robot: str
    obj: str
    composite_pos: str
    robot_pos: str
    obj_pos: str


GeometricEffect = Motion | Compose | Decompose | None


class EffectError(ValueError):
    pass


def classify(action: GroundAction, vocab: Vocabulary) -> GeometricEffect:
    gone = {a[1]: a[2] for a in action.delete if a[0] == "on"}
    new = {a[1]: a[2] for a in action.add if a[0] == "on"}
    for ent, pos in list(new.items()):  # `on` re-asserted where it was: no change
        if gone.get(ent) == pos:
            del gone[ent], new[ent]
    if not gone and not new:
        return None
    for pos in list(gone.values()) + list(new.values()):
        if pos not in vocab.positions:
            raise EffectError(f"{action.text()}: '{pos}' is not a symbolic position derived from the scene")
    if len(gone) == 1 and len(new) == 1 and set(gone) == set(new):
        (ent, p1), = gone.items()
        p2 = new[ent]
        r1, r2 = vocab.positions[p1].roadmap, vocab.positions[p2].roadmap
        if r1 != r2 or r1 == "pl" or vocab.positions[p1].owner != ent or vocab.positions[p2].owner != ent:
            raise EffectError(f"{action.text()}: moves {ent} from {p1} to {p2}, which are not positions of one "
                              f"of its motion roadmaps")
        return Motion(ent, p1, p2, r1)
    if len(new) == 1 and len(gone) == 2:
        (rc, pc), = new.items()
        if rc in vocab.composed and set(gone) == set(vocab.composed[rc]):
            r, o = vocab.composed[rc]
            return Compose(rc, r, o, gone[r], gone[o], pc)
    if len(gone) == 1 and len(new) == 2:
        (rc, pc), = gone.items()
        if rc in vocab.composed and set(new) == set(vocab.composed[rc]):
            r, o = vocab.composed[rc]
            return Decompose(rc, r, o, pc, new[r], new[o])
    raise EffectError(f"{action.text()}: its `on` effects (removes {sorted(gone.items())}, adds "
                      f"{sorted(new.items())}) are neither a motion, a composition nor a decomposition")
