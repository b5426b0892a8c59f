"""What geometric validation has learned about the relaxed problem, handed to the task planner.

The relaxed problem assumes every motion possible (paper section 3). When a motion fails because
an object in the way blocks every path, and still does after its roadmap has grown by two
expansions, the object is a confirmed blocker of that roadmap at that site. For every pair of positions of the roadmap that
the static roadmap connects but that blocker disconnects, the task planner then gets the fact
`(asymov-blocked ENTITY P1 P2 OBJECT OBJECT-POSITION)` and the motion actions the precondition
"no object is where it blocks this motion". Its plans, and so the heuristic, now avoid motions the
geometry forbids in their context; the search itself never forbids an action (every applicable
action keeps a chance to be tried: probabilistic completeness).
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from ..roadmaps.context import ContextConnectivity
from ..roadmaps.roadmap_set import RoadmapSet
from ..symbolic.effects import Motion, classify
from ..symbolic.schema import Atom
from ..symbolic.task import SymbolicTask
from ..symbolic.vocabulary import position_name

BLOCKED = "asymov-blocked"
CONFIRM_GROWTH = 2  # a blocker is confirmed once its roadmap grew by this many expansions since


@dataclass
class Candidate:
    key: str  # roadmap
    entity: str  # the mover
    obj: str  # blocking object (PDDL name)
    site: str  # where it stands
    nodes_seen: int  # roadmap size when it was first seen blocking


class GeometricKnowledge:
    def __init__(self, task: SymbolicTask, rset: RoadmapSet, ctx: ContextConnectivity):
        self.task, self.rset, self.ctx = task, rset, ctx
        self.vocab = task.vocabulary
        self.candidates: dict[tuple[str, str, str], Candidate] = {}
        self.confirmed: set[tuple[str, str, str]] = set()
        self.facts: frozenset[Atom] = frozenset()
        self.blocked: dict[tuple[str, str, str], frozenset[Atom]] = {}  # (entity, p1, p2) -> on-atoms
        self.version = 0  # bumped whenever `facts` change
        self._motion_params = self._find_motion_params()

    # --- learning ---------------------------------------------------------------------------
    def observe(self, motion: Motion, key: str, blockers: tuple[str, ...], sites: dict[str, str]) -> None:
        """A motion failed with these objects in the way (at these sites)."""
        for obj in blockers:
            if obj not in sites:  # a robot in the way: not learned (yet)
                continue
            ck = (key, obj, sites[obj])
            if ck not in self.candidates:
                self.candidates[ck] = Candidate(key, motion.entity, obj, sites[obj],
                                                self.rset.roadmaps[key].num_nodes)

    def refresh(self) -> bool:
        """After the roadmaps changed: confirm candidates that survived a growth of their roadmap
        and recompute every blocked fact. Returns whether the facts changed."""
        for ck, c in self.candidates.items():
            grown = self.rset.roadmaps[c.key].num_nodes - c.nodes_seen
            if ck not in self.confirmed and grown >= CONFIRM_GROWTH * self.rset.settings[c.key].expand_milestones:
                self.confirmed.add(ck)
        facts = set()
        for ck in sorted(self.confirmed):
            c = self.candidates[ck]
            facts |= self._facts_for(c)
        facts = frozenset(facts)
        if facts == self.facts:
            return False
        self.facts = facts
        blocked = defaultdict(set)
        for _, ent, p1, p2, o, q in facts:
            blocked[(ent, p1, p2)].add(("on", o, q))
        self.blocked = {k: frozenset(v) for k, v in blocked.items()}
        self.version += 1
        return True

    def _facts_for(self, c: Candidate) -> set[Atom]:
        positions = sorted(p for p, pos in self.vocab.positions.items()
                           if pos.owner == c.entity and pos.roadmap in ("ti", "ta"))
        site = self.rset.scene.placement(c.site)
        out = set()
        opos = position_name(c.obj, "pl", c.site)
        for p1 in positions:
            for p2 in positions:
                if p1 == p2 or not self.rset.connected(p1, p2):
                    continue
                held = not self._exempt(site, p1, p2)
                if not self.ctx.connected(c.key, p1, p2, ((c.obj, c.site, held),)):
                    out.add((BLOCKED, c.entity, p1, p2, c.obj, opos))
        return out

    def _exempt(self, site, p1: str, p2: str) -> bool:
        """Whether a carried object moving between p1 and p2 is held above an object at `site`."""
        for p in (p1, p2):
            s = self.vocab.positions[p].site
            if s is None:
                continue
            ref = self.rset.scene.placement(s)
            if ref.column == site.column and site.level < ref.level:
                return True
        return False

    # --- use ---------------------------------------------------------------------------------
    def allows(self, motion: Motion, state: frozenset[Atom]) -> bool:
        """Whether no confirmed blocker of this motion is where it blocks it in `state`."""
        b = self.blocked.get((motion.entity, motion.start, motion.goal))
        return not (b and b & state)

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

    def constraints(self) -> dict[str, list[str]]:
        """Preconditions to add to the motion schemas of the task planner's domain."""
        if not self.facts:
            return {}
        return {name: [f"(not (exists (?asymov-o - {self._locatable()} ?asymov-q - {self._position()}) "
                       f"(and ({BLOCKED} {e} {p1} {p2} ?asymov-o ?asymov-q) (on ?asymov-o ?asymov-q))))"]
                for name, (e, p1, p2) in self._motion_params.items()}

    def predicate(self) -> str:
        return (f"({BLOCKED} ?x - {self._locatable()} ?p1 ?p2 - {self._position()} "
                f"?o - {self._locatable()} ?q - {self._position()})")

    def _locatable(self) -> str:
        return self.task.lifted.predicates["on"][0][1]

    def _position(self) -> str:
        return self.task.lifted.predicates["on"][1][1]
