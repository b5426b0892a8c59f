"""What geometric validation has learned about the relaxed problem, handed to the task planner.

The relaxed problem assumes every motion possible (paper section 3). When a motion fails because
objects close off every path (the roadmap connects its ends, the context does not), each such
object at its site becomes a candidate blocker of that mover. A candidate is confirmed for a pair
of the mover's positions only when its separation is *proven* without sampling
(geometry/separation.py): the largest disc inside the mover's parts that meet the object can go
between the two positions among the static obstacles, and not with the object standing at its
site. The task planner then gets the fact `(asymov-blocked ENTITY P1 P2 OBJECT OBJECT-POSITION)`
and the motion actions the precondition "no object is where it blocks this motion", so its plans
(the heuristic) avoid motions that geometry forbids. A sparse roadmap never produces such a fact:
an unproven blocker (a narrow passage not sampled yet, a body that cannot turn) stays the search's
business, and the search itself never forbids an action (every applicable action keeps a chance
to be tried: probabilistic completeness). Three kinds of fact are bets instead, told to the task
planner but not to the improvement phase (ProvenView): a passage narrower than the roadmap's
resolution that the roadmap failed to find for a while, another robot's body that blocked a
motion from where it stands (a body differs from node to node: nothing is proven of it), and the
far side of an object that cuts a mover off where it stands, from any of its positions (`bet_side`).
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from ..geometry.separation import SeparationGrid, as_obstacle, disc_centres, inscribed_disc
from ..roadmaps.roadmap_set import RoadmapSet
from ..scene.collision_rule import stacked_below
from ..symbolic.effects import Motion, classify
from ..symbolic.schema import Atom
from ..symbolic.state import SymbolicState
from ..symbolic.task import SymbolicTask
from ..symbolic.vocabulary import position_name

BLOCKED = "asymov-blocked"
APART = "asymov-apart"  # (asymov-apart ENTITY P1 P2): no roadmap path the entity can be on joins them
GRID_CELL = 0.025  # m: side of the proof's grid cells (a gap must be ~2 cells narrower than the disc)
CONFIRM_GROWTH = 2  # expansions of its roadmap after which a passage narrower than the resolution counts


@dataclass
class Candidate:
    key: str  # roadmap
    entity: str  # the mover
    obj: str  # blocking object (PDDL name), or the composed robot whose load blocks
    site: str  # where it stands (a load: the site its holder holds it over)
    nodes_seen: int  # roadmap size when it was first seen blocking
    position: str | None = None  # a load: its holder's position (the fact's `on` atom)


class GeometricKnowledge:
    def __init__(self, task: SymbolicTask, rset: RoadmapSet, fixed_roadmaps: bool = False):
        """`fixed_roadmaps`: the roadmaps will not grow during the search (no expansion), so a
        motion between positions that no component its mover can reach joins is impossible for
        good: the task planner is told so from the start (the facts `(asymov-apart E P1 P2)`)."""
        self.task, self.rset = task, rset
        self.vocab = task.vocabulary
        # what can be in a motion's way as a body: the robots and their compositions (`bet`)
        self._robots = set(self.vocab.composed) | {r.pddl_name.lower() for r in rset.scene.robots}
        self.candidates: dict[tuple[str, str, str], Candidate] = {}
        self.apart: frozenset[tuple[str, str, str]] = self._apart() if fixed_roadmaps else self._nodeless()
        self.facts: frozenset[Atom] = frozenset((APART,) + m for m in self.apart)
        self.blocked: dict[tuple[str, str, str], frozenset[Atom]] = {}  # (entity, p1, p2) -> on-atoms
        self.proven: dict[tuple[str, str, str], frozenset[Atom]] = {}  # the same, proven ones only
        self.version = 0  # bumped whenever `facts` change
        self._motion_params = self._find_motion_params()
        self._proven: dict[tuple[str, str, str], frozenset[Atom]] = {}  # separations proven
        self._narrow: dict[tuple[str, str, str], frozenset[Atom]] = {}  # ...once the disc is grown
        self._admitted: set[tuple[str, str, str]] = set()  # narrow ones the roadmap failed long enough
        self._bets: set[Atom] = set()  # another robot's body in the way where it stands (`bet`)
        self._new_bets = False
        self._sides: set[tuple] = set()  # (mover, roadmap, node, object, site) whose side was bet on (`bet_side`)
        self._tried_apart: set[tuple[str, str, str]] = set()  # motions `prove_apart` has tried
        self._grids: dict[tuple, SeparationGrid] = {}
        self._labels: dict[tuple, set[int]] = {}
        self._node_label_cache: dict[tuple, tuple] = {}  # (key, node, held, obj, site) -> `_node_labels`

    # --- learning ---------------------------------------------------------------------------
    def observe(self, motion: Motion, blockers: tuple[str, ...], sites: dict[str, str],
                state: SymbolicState | None = None) -> None:
        """A motion failed with these objects (at these sites) or robots in the way (where `state`
        has them). Of another robot only a load it holds over a site can be learned: wherever the
        robot stands at that position, its load is there (when its shapes do not depend on the
        approach: discs about its axis); a robot's own body differs from node to node."""
        key = self.rset.key_of(motion.entity)
        if self.rset.is_arm(key):
            return  # the separation proofs are planar (geometry/separation.py): nothing learned for an arm
        at = {a[1]: a[2] for a in state.atoms if a[0] == "on"} if state is not None else {}
        for obj in blockers:
            position = None
            if obj in sites:
                site = sites[obj]
            else:
                pos = self.vocab.positions.get(at.get(obj, ""))
                if obj not in self.vocab.composed or pos is None or pos.site is None or not self._round_load(obj):
                    continue  # a robot's body in the way: no proof (it differs from node to node)
                site, position = pos.site, at[obj]
            ck = (key, obj, site)
            if ck not in self.candidates:
                self.candidates[ck] = Candidate(key, motion.entity, obj, site, self.rset.roadmaps[key].num_nodes,
                                                position)

    def _round_load(self, composed: str) -> bool:
        """Whether the object a composed robot holds is discs about its own axis (the same shape
        whatever the grasp's approach angle)."""
        obj = self.rset.scene.object(self.vocab.entity_of[self.vocab.composed[composed][1]])
        return obj.turning_shape() is None

    def _shapes(self, obj: str):
        """The shapes that block: an object's, or the load of a composed robot."""
        held = self.vocab.composed.get(obj, (None, obj))[1]
        return self.rset.scene.object(self.vocab.entity_of[held]).shapes

    def bet(self, motion: Motion, blockers: tuple[str, ...], state: SymbolicState) -> bool:
        """The motion failed with other robots in the way: bet that it stays blocked while each
        of them stands at its position in `state` (a body differs from node to node: nothing is
        proven; re-instantiation may yet give the robot a node that lets the motion pass). The
        bet is told to the task planner, so that its plans move those robots first; the
        improvement phase leaves it out (ProvenView) and the search never skips the motion for
        it. Returns whether the facts changed. (Betting only once re-instantiation had failed, or
        only at a second failure, was slower on two fork-lifts in GHTP-3 (3): 22-98 s and 66-90 s
        against 22-36 s over seeds 0-4.)"""
        if self.rset.is_arm(self.rset.key_of(motion.entity)):
            return False  # as observe: the facts are planar
        at = {a[1]: a[2] for a in state.atoms if a[0] == "on"}
        new = {(BLOCKED, motion.entity, motion.start, motion.goal, obj, at[obj])
               for obj in blockers if obj in self._robots and obj in at} - self._bets
        if not new:
            return False
        self._bets |= new
        self._new_bets = True
        return self.refresh()

    def refresh(self) -> bool:
        """Prove what the new candidates separate, admit the narrow passages whose roadmap has
        grown enough since, and recompute the facts. Returns whether the facts changed."""
        changed, self._new_bets = self._new_bets, False
        for ck, c in self.candidates.items():
            if ck not in self._proven:
                self._proven[ck] = frozenset(self._facts_for(c, 0.0))
                self._narrow[ck] = frozenset(self._facts_for(c, self._resolution(c.key))) - self._proven[ck]
                changed = changed or bool(self._proven[ck])
            if ck in self._admitted or not self._narrow[ck]:
                continue
            grown = self.rset.roadmaps[c.key].num_nodes - c.nodes_seen
            if grown >= CONFIRM_GROWTH * self.rset.settings[c.key].expand_milestones:
                self._admitted.add(ck)
                changed = True
        if not changed:
            return False
        proven = frozenset().union(*self._proven.values())
        facts = proven.union(*(self._narrow[ck] for ck in self._admitted), self._bets,
                             ((APART,) + m for m in self.apart))
        if facts == self.facts:
            return False
        self.facts = facts
        self.blocked, self.proven = _by_motion(facts - self._apart_facts()), _by_motion(proven)
        self.version += 1
        return True

    def prove_apart(self, motions) -> bool:
        """Those of `motions` whose ends the static world alone provably separates (the facts'
        proof without an object: the largest disc inside one of the mover's parts cannot go from
        any node of one end to any node of the other among the obstacles) become apart for good,
        as with fixed roadmaps: no roadmap growth can join them (issue 14 part 2). Each motion is
        tried once. Returns whether the facts changed."""
        new = set()
        for m in motions:
            mk = (m.entity, m.start, m.goal)
            if mk in self.apart or mk in self._tried_apart:
                continue
            self._tried_apart.add(mk)
            key = self.rset.key_of(m.entity)
            if self.rset.is_arm(key):
                continue  # (the proofs are planar)
            disc = self._disc(key, True)
            if disc[0] <= 0:
                continue
            ends = [self._position_labels(key, p, disc, None, None) for p in (m.start, m.goal)]
            if all(ends) and not ends[0] & ends[1]:  # (no claim where the grid cannot place the mover)
                new.add(mk)
        if not new:
            return False
        self.apart = self.apart | new
        self.facts = self.facts | {(APART,) + mk for mk in new}
        self.version += 1
        return True

    @property
    def settled(self) -> bool:
        """Whether every fact is a proof (no bet, no narrow passage admitted unproven): a state
        from which the task planner then finds no plan has none, whatever the roadmaps become."""
        return not self._bets and not self._admitted

    def _apart(self) -> frozenset[tuple[str, str, str]]:
        """(entity, p1, p2) of every motion of the task whose positions no component reachable by
        its mover joins (RoadmapSet.connected, this version of the roadmaps)."""
        out = set()
        for a in self.task.actions:
            m = classify(a, self.vocab)
            if isinstance(m, Motion) and not self.rset.connected(m.start, m.goal):
                out.add((m.entity, m.start, m.goal))
        return frozenset(out)

    def _nodeless(self) -> frozenset[tuple[str, str, str]]:
        """(entity, p1, p2) of every motion to or from a position without a node (none of its
        configurations is free of the static world): positions gain no nodes once the roadmaps
        are built, so no expansion can make these valid, and the task planner is told so from the
        start (it kept routing a load through such a placement, and the search ran to its limit)."""
        out = set()
        for a in self.task.actions:
            m = classify(a, self.vocab)
            if isinstance(m, Motion) and not (self.rset.position_nodes(m.start) and self.rset.position_nodes(m.goal)):
                out.add((m.entity, m.start, m.goal))
        return frozenset(out)

    def _apart_facts(self) -> frozenset[Atom]:
        return frozenset((APART,) + m for m in self.apart)

    @property
    def confirmed(self) -> set[tuple[str, str, str]]:
        """Candidates that contribute facts: proven, or narrow and admitted."""
        return {ck for ck, f in self._proven.items() if f or ck in self._admitted}

    # --- proofs -------------------------------------------------------------------------------
    def _grid(self, radius: float, obj: str | None, site: str | None) -> SeparationGrid:
        gk = (radius, obj, site)
        if gk not in self._grids:
            scene = self.rset.scene
            placed = [as_obstacle(obj, self._shapes(obj), scene.placement(site).pose)] if obj is not None else []
            self._grids[gk] = SeparationGrid(scene.workspace, scene.obstacles, radius, min(GRID_CELL, radius / 4),
                                             placed)
        return self._grids[gk]

    def _position_labels(self, key: str, position: str, disc: tuple, obj: str | None, site: str | None) -> set[int]:
        lk = (key, position, disc, obj, site)
        if lk not in self._labels:
            nodes = sorted(self.rset.position_nodes(position))
            states = self.rset.roadmaps[key].states[nodes] if nodes else np.zeros((0, 3))
            self._labels[lk] = self._grid(disc[0], obj, site).labels_at(disc_centres(states, disc))
        return self._labels[lk]

    def _resolution(self, key: str) -> float:
        scene = self.rset.scene
        return (scene.transfer if key.endswith("/ta") else scene.transit).resolution

    def _facts_for(self, c: Candidate, grow: float) -> set[Atom]:
        """The pairs of the mover's positions that the object at its site provably separates for
        the mover's disc grown by `grow` (0: the mover itself)."""
        positions = self._positions_of(c.entity)
        site = self.rset.scene.placement(c.site)
        discs = {held: (d[0] + grow, d[1], d[2]) for held, d in (
            (True, self._disc(c.key, True)),
            (False, self._disc(c.key, False)))}  # held part exempt (held above the object)
        out = set()
        opos = c.position or position_name(c.obj, "pl", c.site)
        # `_exempt` per position, and the labels per (position, disc), looked up once each: the
        # pairs of positions are thousands (GHTP-5: 76 positions a mover)
        load = c.position is not None
        exempt_from = {p: self._exempt(site, p, p, load=True) if load else self._exempt(site, p, p)
                       for p in positions}
        labels: dict[tuple, set[int]] = {}

        def label(p: str, held: bool, with_object: bool) -> set[int]:
            got = labels.get((p, held, with_object))
            if got is None:
                got = labels[(p, held, with_object)] = self._position_labels(
                    c.key, p, discs[held], *((c.obj, c.site) if with_object else (None, None)))
            return got

        for p1 in positions:
            for p2 in positions:
                if p1 == p2:
                    continue
                held = not (exempt_from[p1] if load else exempt_from[p1] or exempt_from[p2])
                if discs[held][0] <= 0:
                    continue
                if not label(p1, held, False) & label(p2, held, False):  # not the object's doing
                    continue
                if not label(p1, held, True) & label(p2, held, True):
                    out.add((BLOCKED, c.entity, p1, p2, c.obj, opos))
        return out

    def _exempt(self, site, p1: str, p2: str, load: bool = False) -> bool:
        """Whether a carried object moving between p1 and p2 may be held above an object at
        `site` (taken at one end or put at the other: the proof assumes either), or pass above or
        below another robot's `load` held over `site` (two loads just taken from one column: the
        proof assumes it whenever p1 is in that column, the load may have been just taken there)."""
        if load:
            start = self.vocab.positions[p1].site
            return start is not None and self.rset.scene.placement(start).column == site.column
        ends = (self.vocab.positions[p].site for p in (p1, p2))
        return any(stacked_below(site, self.rset.scene.placement(s)) for s in ends if s is not None)

    # --- use ---------------------------------------------------------------------------------
    def allows(self, motion: Motion, state: SymbolicState) -> bool:
        """Whether the motion's ends can be joined and no confirmed blocker of this motion is
        where it blocks it in `state`."""
        key = (motion.entity, motion.start, motion.goal)
        b = self.blocked.get(key)
        return key not in self.apart and not (b and b & state.atoms)

    def depends(self, motion: Motion):
        """What `allows(motion, state)` reads of this knowledge: while it stays equal, so do the
        answers in every state (the state-space backend works a motion's refusals out again
        only when it changed)."""
        key = (motion.entity, motion.start, motion.goal)
        return key in self.apart, self.blocked.get(key)

    def restricted(self) -> set[tuple[str, str, str]]:
        """The motions (entity, p1, p2) that `allows` refuses in some state; it allows the rest
        everywhere."""
        return set(self.blocked) | set(self.apart)

    def proven_impossible(self, motion: Motion, state: SymbolicState) -> bool:
        """Whether the motion cannot be valid: its ends are apart in roadmaps that will not grow,
        or an object where it stands in `state` provably separates them (no roadmap growth can
        make it valid), so the search need not try it (a narrow passage admitted without proof is
        not such a case)."""
        key = (motion.entity, motion.start, motion.goal)
        b = self.proven.get(key)
        return key in self.apart or bool(b and b & state.atoms)

    def separated_here(self, motion: Motion, geo) -> bool:
        """Whether the mover, at the node it stands on in `geo`, is provably separated from every
        node of the motion's goal by one object observed as a blocker, where it stands now (issue
        14 part 1): a position whose nodes lie on both sides of that object is not separated as a
        whole, but the side the mover is on may be. The proof is the one of the facts (a disc
        inside the mover, the conservative grid of the static world plus that object), for the
        mover's own node; nothing is claimed when the grid cannot place the mover."""
        return self._separating(motion, geo) is not None

    def bet_side(self, motion: Motion, geo) -> bool:
        """The motion is separated from where its mover stands (`separated_here`): bet that, while
        the object that separates it stays, the mover reaches from none of its positions those
        whose every node lies on the far side of that object. The task planner knew only that
        the position the mover stands at is not cut off as a whole: its plans led the mover to
        another position with nodes on both sides (a grasp of another object at the same
        placement, the same nodes) and on from there, and the search tried every such detour
        (domains/warehouse, an alcove whose mouth a drum fills: 1,361 steps for a 12-action
        plan, docs/search.md). Not proven for a mover on the far side already (a body there
        stays there), so a bet: the improvement phase leaves it out, and the search never skips
        a motion for it. Returns whether the facts changed."""
        found = self._separating(motion, geo)
        if found is None:
            return False
        key, node, obj, site = found
        if (motion.entity, key, node, obj, site) in self._sides:
            return False
        self._sides.add((motion.entity, key, node, obj, site))
        placement = self.rset.scene.placement(site)
        positions = self._positions_of(motion.entity)
        exempt = {p: self._exempt(placement, p, p) for p in positions}  # (as _facts_for: per end)
        far = {held: {p for p in positions if self._cut_off(key, node, held, obj, site, p)} for held in (True, False)}
        opos = position_name(obj, "pl", site)
        new = {(BLOCKED, motion.entity, p1, p2, obj, opos) for p1 in positions for p2 in positions
               if p1 != p2 and p2 in far[not (exempt[p1] or exempt[p2])]} - self._bets
        if not new:
            return False
        self._bets |= new
        self._new_bets = True
        return self.refresh()

    def _separating(self, motion: Motion, geo) -> tuple[str, int, str, str] | None:
        """(roadmap, node, object, site) of the first observed blocker, where it stands in `geo`,
        that cuts the mover off from the motion's goal where it stands; None if none does."""
        g = dict(geo)
        here = g.get(motion.entity)
        if here is None or here[0] != "node" or self.rset.is_arm(here[1]):
            return None
        key, node = here[1], here[2]
        for (ck, obj, site), c in self.candidates.items():
            if ck != key or c.position is not None or g.get(obj) != ("site", site):
                continue
            held = not self._exempt(self.rset.scene.placement(site), motion.start, motion.goal)
            if self._cut_off(key, node, held, obj, site, motion.goal):
                return key, node, obj, site
        return None

    def _cut_off(self, key: str, node: int, held: bool, obj: str, site: str, position: str) -> bool:
        """Whether the object at the site provably cuts the mover at `node` off from every node of
        `position` (its disc, with the held part if `held`), where the static world alone does not."""
        disc, mine, free = self._node_labels(key, node, held, obj, site)
        if disc[0] <= 0 or not mine or not (free & self._position_labels(key, position, disc, None, None)):
            return False  # the grid cannot place the mover, or the static world alone separates
        return not (mine & self._position_labels(key, position, disc, obj, site))

    def _disc(self, key: str, held: bool) -> tuple[float, float, float]:
        """The disc the proofs move for a mover on roadmap `key`: the largest inside one of its
        body's parts, or of its body's and its load's when the load counts (`held`)."""
        parts = self.rset.footprints[key].parts
        return inscribed_disc(parts.get("body", ()) + (parts.get("held", ()) if held else ()))

    def _positions_of(self, entity: str) -> list[str]:
        """The mover's transit and transfer positions, in name order."""
        return sorted(p for p, pos in self.vocab.positions.items() if pos.owner == entity and pos.roadmap in ("ti", "ta"))

    def _node_labels(self, key: str, node: int, held: bool, obj: str, site: str) -> tuple:
        """(the mover's disc, its grid labels with the object at the site, without it) at one
        node, once each (the search asks for every candidate motion of every state)."""
        nk = (key, node, held, obj, site)
        got = self._node_label_cache.get(nk)
        if got is None:
            disc = self._disc(key, held)
            if disc[0] <= 0:
                got = (disc, set(), set())
            else:
                centres = disc_centres(self.rset.roadmaps[key].states[node:node + 1], disc)
                got = (disc, self._grid(disc[0], obj, site).labels_at(centres),
                       self._grid(disc[0], None, None).labels_at(centres))
            self._node_label_cache[nk] = got
        return got

    def _find_motion_params(self) -> dict[str, tuple[str, str, str]]:
        """For each action schema whose ground actions are motions: the parameters that hold the
        mover, its start and its goal (read off a ground instance)."""
        out: dict[str, tuple[str, str, str]] = {}
        schemas = {a.name: a for a in self.task.lifted.actions}
        for a in self.task.actions:
            if a.name in out:
                continue
            m = classify(a, self.vocab)
            if not isinstance(m, Motion):
                continue
            params = [v for v, _ in schemas[a.name].params]
            try:
                out[a.name] = tuple(params[a.args.index(x)] for x in (m.entity, m.start, m.goal))
            except ValueError:
                continue
        return out

    def proven_only(self) -> "ProvenView":
        """This knowledge without the narrow passages admitted unproven (a view that follows it)."""
        return ProvenView(self)

    def constraints(self) -> dict[str, list[str]]:
        """Preconditions to add to the motion schemas of the task planner's domain."""
        if not self.facts:
            return {}
        return {name: [f"(not (exists (?asymov-o - {self._locatable()} ?asymov-q - {self._position()}) "
                       f"(and ({BLOCKED} {e} {p1} {p2} ?asymov-o ?asymov-q) (on ?asymov-o ?asymov-q))))"]
                + ([f"(not ({APART} {e} {p1} {p2}))"] if self.apart else [])
                for name, (e, p1, p2) in self._motion_params.items()}

    def predicates(self) -> tuple[str, ...]:
        """The declarations of the facts' predicates."""
        blocked = (f"({BLOCKED} ?x - {self._locatable()} ?p1 ?p2 - {self._position()} "
                   f"?o - {self._locatable()} ?q - {self._position()})")
        apart = f"({APART} ?x - {self._locatable()} ?p1 ?p2 - {self._position()})"
        return (blocked, apart) if self.apart else (blocked,)

    def _locatable(self) -> str:
        return self.task.lifted.predicates["on"][0][1]

    def _position(self) -> str:
        return self.task.lifted.predicates["on"][1][1]


def _by_motion(facts: frozenset[Atom]) -> dict[tuple[str, str, str], frozenset[Atom]]:
    """(entity, p1, p2) -> the `on` atoms that block that motion."""
    out = defaultdict(set)
    for _, ent, p1, p2, o, q in facts:
        out[(ent, p1, p2)].add(("on", o, q))
    return {k: frozenset(v) for k, v in out.items()}


class ProvenView:
    """A view of the search's knowledge (oracle/knowledge.py) without the narrow passages it
    admitted unproven: facts and `allows` as if only proven separations (and, with fixed
    roadmaps, the ends no roadmap joins) had been learned. Learning goes on in the knowledge
    itself; this view follows it."""

    def __init__(self, knowledge):
        self.k = knowledge

    @property
    def facts(self) -> frozenset:
        proven = self.k.proven
        return frozenset(f for f in self.k.facts if f[0] != BLOCKED or ("on",) + tuple(f[4:6]) in
                         proven.get(tuple(f[1:4]), ()))

    @property
    def blocked(self) -> dict:
        return self.k.proven

    @property
    def version(self) -> int:
        return self.k.version

    @property
    def apart(self) -> frozenset:
        return self.k.apart

    @property
    def settled(self) -> bool:
        return True  # (proofs only)

    def allows(self, motion: Motion, state: SymbolicState) -> bool:
        key = (motion.entity, motion.start, motion.goal)
        b = self.k.proven.get(key)
        return key not in self.k.apart and not (b and b & state.atoms)

    def depends(self, motion: Motion):
        key = (motion.entity, motion.start, motion.goal)
        return key in self.k.apart, self.k.proven.get(key)

    def restricted(self) -> set[tuple[str, str, str]]:
        return set(self.k.proven) | set(self.k.apart)

    def separated_here(self, motion: Motion, geo) -> bool:
        return self.k.separated_here(motion, geo)

    def constraints(self) -> dict[str, list[str]]:
        return self.k.constraints()

    def predicates(self) -> tuple[str, ...]:
        return self.k.predicates()
