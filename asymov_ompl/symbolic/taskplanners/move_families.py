"""Move families: ground actions that move one atom to another with all else equal, found from
the actions alone (a robot's transits between its positions are the common case). The state-space
backend keeps each family as hubs instead of a transition per pair (state_space.py)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from ..grounding import GroundAction
from ..schema import Atom


class MoveFamily(NamedTuple):
    """Actions (x -> y) with precondition C + x, negative precondition N, delete D + x, add A + y:
    C, N, D, A as bit masks over the atoms, and {(x, y): the action ids, in order}."""
    pre: int
    neg: int
    delete: int
    add: int
    pairs: dict[tuple[Atom, Atom], list[int]]


def move_families(actions: Sequence[GroundAction], atoms: Sequence[Atom] | None = None,
                  masks: Sequence[tuple[int, int, int, int]] | None = None) -> list[MoveFamily]:
    """Groups of ground actions that each move one atom x to another atom y of the same
    predicate (equal in the same arguments), with the rest of the action the same for all.
    Kept only where the group holds the action for every x and y of it (a complete product: a
    robot's transits between all of its positions) and saves transitions (more pairs than xs and
    ys); if an x is also a y, D <= A <= C is required too, so that the hub's way back to x from a
    state with x is that state itself. An action belongs to one group at most (the larger groups
    first). `atoms` numbers the atoms (bit i is atoms[i]; sorted atoms of the actions if not
    given) and `masks` gives each action's (pre, neg, delete, add) over those bits, as the
    caller may hold them already."""
    if atoms is None:
        atoms = sorted({x for a in actions for part in (a.pre, a.pre_neg, a.add, a.delete) for x in part})
    if masks is None:
        bit = {x: i for i, x in enumerate(atoms)}
        masks = [tuple(sum(1 << bit[x] for x in part) for part in (a.pre, a.pre_neg, a.delete, a.add))
                 for a in actions]
    groups: dict[tuple, dict[tuple[Atom, Atom], list[int]]] = {}
    for i, (pre, neg, delete, add) in enumerate(masks):
        moved = pre & delete & ~add
        if not moved:
            continue
        new = add & ~pre
        if not new:
            continue
        if moved & (moved - 1) or new & (new - 1):
            moves = [(bx, by) for bx in _bits(moved) for by in _bits(new)]
        else:  # one atom out, one in: the common case, without the generators
            moves = ((moved.bit_length() - 1, new.bit_length() - 1),)
        for bx, by in moves:
            x, y = atoms[bx], atoms[by]
            if y[0] != x[0] or len(y) != len(x):
                continue
            same = tuple(k for k in range(1, len(x)) if x[k] == y[k])
            key = (x[0], len(x), same, tuple(x[k] for k in same),
                   pre ^ (1 << bx), neg, delete ^ (1 << bx), add ^ (1 << by))  # (bx is in pre and delete, by in add)
            groups.setdefault(key, {}).setdefault((x, y), []).append(i)
    valid = []
    for key, pairs in groups.items():
        xs, ys = {x for x, _ in pairs}, {y for _, y in pairs}
        if len(pairs) <= len(xs) + len(ys) or any((x, y) not in pairs for x in xs for y in ys if x != y):
            continue
        rest_pre, rest_neg, rest_del, rest_add = key[4:]
        if xs & ys and not (rest_del & ~rest_add == 0 and rest_add & ~rest_pre == 0):
            continue
        valid.append(MoveFamily(rest_pre, rest_neg, rest_del, rest_add, pairs))
    valid.sort(key=lambda g: -len(g.pairs))  # stable: among equals, the order of the actions
    taken: set[int] = set()
    families = []
    for g in valid:
        ids = {i for found in g.pairs.values() for i in found}
        if ids & taken:
            continue
        taken |= ids
        families.append(g)
    return families


def _bits(m: int):
    """The set bits of m, lowest first."""
    while m:
        low = m & -m
        yield low.bit_length() - 1
        m ^= low
