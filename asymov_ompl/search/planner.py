"""aSyMov's A*-like forward search over hybrid states (paper section 4, Fig. 4).

One step is the *extend state* procedure: pick a state from the front (best f first, with some
randomness), list its symbolically applicable actions, score each by the task planner's plan length
from its successor, choose one at random (better ones likelier, every one with probability at least
epsilon), validate its geometric effect in the state's context (motions on the roadmaps, checked
lazily against the other objects), and on success add the successor to the front. A failed
validation raises the state's cost and keeps the action attached to the state, so that it can be
tried again after a roadmap expansion.
"""
from __future__ import annotations

import math
import random
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable

from ..symbolic.effects import Compose, Decompose, Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.state import SymbolicState
from ..symbolic.task import SymbolicTask
from .heuristic import PlanLengthHeuristic
from .oracle import GeometryOracle, Knowledge, Outcome
from ..symbolic.taskplanners.base import DeadlineReached, NoPlanInTime
from .stats import SearchStats, process_cpu_s


EXPAND = "roadmap-expansion"  # the expansion action offered beside the applicable ones
EXPANSION_BASE = 2.0  # an expansion scores this much worse than the best action of a fresh state...
EXPANSION_PER_FAILURE = 3.0  # ...and this much better for each failed validation from the state
REINSTANTIATION_TRIES = 3  # other instances of an earlier target tried per failed motion
IMPROVE_PROVEN_ONLY = True  # the improvement phase's heuristic knows only proven separations (False: for comparisons)


@dataclass
class SearchOptions:
    max_steps: int = 5000
    time_limit_s: float = 60.0
    deadline: float | None = None  # perf_counter time to stop at (the run's limit); None: start + time_limit_s
    # the choice among a state's actions: softmax over their scores (plan-length units) mixed with
    # a uniform share. A state has one candidate per position a robot can drive to (dozens on
    # GHTP-3, more with every disk or robot), most of them one action worse than the best: at
    # 0.3 their weights (e^-3.3 each) together outweighed the best one, and each such choice is
    # a motion validated for nothing; at 0.1 (e^-10 each) the best is taken unless it ties, and
    # the uniform share keeps every action possible (benchmarks/README.md, "Search that wastes little")
    temperature: float = 0.1
    epsilon: float = 0.01  # share of the choice spread uniformly over all candidate actions
    state_epsilon: float = 0.02  # chance of extending a random front state instead of the best
    failure_penalty: float = 0.25  # added to a state's f per failed validation
    expansion: bool = True
    reinstantiation: bool = True  # re-instantiate an earlier target whose instance blocks a motion
    verbose: bool = False
    # anytime improvement: after the first plan, search this many more seconds for a shorter one
    # (0: stop at the first plan); max_steps and the deadline still bound it
    improve_s: float = 0.0
    on_improve: Callable[[int, int, float], None] | None = None  # (old length, new length, seconds)


@dataclass(eq=False)
class Node:
    sym: SymbolicState
    geo: tuple
    g: int
    h: float
    parent: Node | None = None
    action: GroundAction | None = None
    outcome: Outcome | None = None
    failures: int = 0
    epoch: int = 0  # the heuristic's epoch when h was computed
    next_score: float | None = None  # score of its best action not tried yet (None: not scored, use h)
    tried: set = field(default_factory=set)
    pending: list = field(default_factory=list)  # applicable, failed validation: retry after expansion
    pending_scores: list = field(default_factory=list)  # their scores when they were chosen

    def f(self, penalty: float) -> float:
        rest = self.h if self.next_score is None else self.next_score
        return self.g + rest + penalty * self.failures


@dataclass
class SearchResult:
    solved: bool
    steps: list[tuple[GroundAction, Outcome]]  # the plan: actions with their geometric outcome
    stats: SearchStats
    reason: str = ""  # why the search stopped without a plan
    failures: list[dict] = field(default_factory=list)  # most frequent validation failures


class HybridSearch:
    def __init__(self, task: SymbolicTask, geometry: GeometryOracle, heuristic: PlanLengthHeuristic,
                 options: SearchOptions, rng: random.Random, stats: SearchStats,
                 knowledge: Knowledge | None = None):
        self.task, self.geometry, self.heuristic, self.knowledge = task, geometry, heuristic, knowledge
        self.opt, self.rng, self.stats = options, rng, stats
        self.failure_reasons: Counter = Counter()
        self._instances: dict[tuple, set[int]] = {}  # (state, action) -> goal nodes its motion was given
        self._reinstantiated: set[tuple] = set()  # (state, action, roadmap version) already tried

    def run(self) -> SearchResult:
        t0, c0 = time.perf_counter(), process_cpu_s()
        end = self.opt.deadline if self.opt.deadline is not None else t0 + self.opt.time_limit_s
        self.heuristic.deadline = end  # a task-planner call stops there too
        self._front: list[Node] = []
        self._best: Node | None = None  # the shortest plan's goal state so far (anytime improvement)
        self._proven = False  # the heuristic knows only proven separations (its lengths bound plans)
        goal, reason = None, ""
        try:
            goal, reason = self._search(t0, end)
        except DeadlineReached:
            reason = f"time limit reached ({self.opt.time_limit_s:g} s)"
            goal = self._best  # the improvement phase's end (or the time limit) stopped a call in flight
            if goal is not None and self.stats.improve is not None:
                self._improvement_stopped(end)
        except NoPlanInTime as e:  # a limit too: the task planner's time per call
            reason = f"the task planner gave up: {e}"
            goal = self._best
            if goal is not None and self.stats.improve is not None:
                self._improvement_stopped(end)
        self.stats.wall_time_s = time.perf_counter() - t0
        self.stats.cpu_time_s = process_cpu_s() - c0
        for name, value in self.geometry.counters().items():
            setattr(self.stats, name, value)
        self.stats.front_size = len(self._front)
        steps = []
        n = goal
        while n is not None and n.parent is not None:
            steps.append((n.action, n.outcome))
            n = n.parent
        steps.reverse()
        self.stats.plan_length = len(steps)
        fails = [{"action": a, "reason": r, "count": c} for (a, r), c in self.failure_reasons.most_common(5)]
        return SearchResult(goal is not None, steps, self.stats, reason if goal is None else "", fails)

    def _search(self, t0: float, end: float) -> tuple[Node | None, str]:
        """The main loop: the goal node (or None) and why it stopped. With `improve_s`, the loop
        goes on after the first plan until a bound stops it (_improved)."""
        root = Node(self.task.init, self.geometry.initial(), 0, self.heuristic.value(self.task.init),
                    epoch=self.heuristic.epoch)
        front = self._front = [root]
        seen: dict[tuple, list[Node]] = {(root.sym.atoms, root.geo): [root]}  # states met, by atoms and geometry
        goal = root if self.task.is_goal(root.sym) else None
        improving = self.opt.improve_s > 0
        if improving:
            self.stats.improve = {"seconds": self.opt.improve_s, "first_length": None, "first_time_s": None,
                                  "first_steps": None, "final_length": None, "final_time_s": None,
                                  "lengths": [], "stopped_by": None}
            if goal is not None:
                self._improved(goal, t0, end)
        reason = ""
        while goal is None or improving:
            if not front:
                reason = self._exhausted(root)
                break
            if self.stats.steps >= self.opt.max_steps:
                reason = f"step limit reached ({self.opt.max_steps} steps)"
                break
            if time.perf_counter() > end:
                reason = f"time limit reached ({self.opt.time_limit_s:g} s)"
                break
            if goal is not None and time.perf_counter() > self._improve_end:
                break
            node = self._pick(front)
            self.stats.steps += 1
            for child in self._extend(node, front):
                if improving and goal is not None and not (child.g < goal.g and self.task.is_goal(child.sym)) \
                        and (child.g + 1 >= goal.g or child.g + self._bound(child) >= goal.g):
                    continue  # cannot lead to a shorter plan (anytime improvement)
                met = seen.setdefault((child.sym.atoms, child.geo), [])
                if not any(old.g <= child.g and self.task.dominates(old.sym, child.sym) for old in met):
                    met.append(child)
                    front.append(child)
                    self.stats.states_generated += 1
                    if self.task.is_goal(child.sym) and (goal is None or (improving and child.g < goal.g)):
                        goal = child
                        if improving:
                            self._improved(goal, t0, end)
            if self.opt.verbose and self.stats.steps % 10 == 0:
                best = min((n.h for n in front), default=math.inf)
                print(f"step {self.stats.steps}: front {len(front)}, best h {best:g}, "
                      f"{self.stats.expansions} expansions, {self.stats.reinstantiations} re-instantiations, "
                      f"{self.stats.validations_failed}/"
                      f"{self.stats.validations} validations failed, {time.perf_counter() - t0:.2f} s",
                      file=sys.stderr, flush=True)
        if goal is not None and improving:
            self._improvement_stopped(end)
        return goal, reason

    def _exhausted(self, root: Node) -> str:
        """Why an empty front ended the search: the actions tried all failed, or none was worth
        trying (the task planner finds no plan from the start with what geometry rules out)."""
        if self.stats.validations or math.isfinite(root.h):
            return "the search space is exhausted: no applicable action can be validated"
        why = "the search space is exhausted: the task planner finds no plan from the initial state"
        apart = len(self.knowledge.apart) if self.knowledge is not None else 0
        if apart and not self.opt.expansion:
            why += (f" with the {apart} motions whose ends no roadmap component joins left out (roadmap expansion "
                    f"is off; with it, or with larger roadmaps, they may be joined)")
        elif apart:  # (prove_apart: the static world alone separates their ends; or an end has no node)
            why += (f" with the {apart} motions the static world provably rules out left out (their ends "
                    f"separated, or an end with no configuration free of it)")
        return why

    # --- anytime improvement -------------------------------------------------------------------
    def _improved(self, goal: Node, t0: float, end: float) -> None:
        """A plan shorter than any before (or the first): record it and bound the front by it.
        Every action costs 1 and a state that is not a goal needs at least one more action, so a
        state with g + 1 >= the best length cannot lead to a shorter plan and leaves the front; so
        does one whose g plus its shortest relaxed plan reaches it (_bound: a grounded backend,
        proven knowledge only; a searching backend's plan length is no bound)."""
        t = time.perf_counter() - t0
        imp = self.stats.improve
        if self._best is None:
            imp.update(first_length=goal.g, first_time_s=t, first_steps=self.stats.steps)
            self._improve_end = time.perf_counter() + self.opt.improve_s
            self.heuristic.deadline = min(end, self._improve_end)  # a call in flight stops there too
            if IMPROVE_PROVEN_ONLY:
                self._drop_guesses()
        elif self.opt.on_improve is not None:
            self.opt.on_improve(self._best.g, goal.g, t)
        imp.update(final_length=goal.g, final_time_s=t)
        imp["lengths"].append([goal.g, t])
        self._best = goal
        self._front[:] = [n for n in self._front if n.g + 1 < goal.g and n.g + self._bound(n) < goal.g]

    def _bound(self, node: Node) -> float:
        """A lower bound on the actions `node` still needs, from the heuristic once it knows only
        proven separations (a plan that geometry allows avoids every proven-impossible motion, so
        no plan is shorter than the shortest relaxed one); 0 before that."""
        return self.heuristic.lower_bound(node.sym) if self._proven else 0.0

    def _drop_guesses(self) -> None:
        """From the first plan on, the heuristic knows only the separations that are proven: a
        passage narrower than the roadmap resolution that the roadmap failed to find for a while
        was admitted as blocked (oracle/knowledge.py), a bet that gets a first plan sooner and
        hides every plan through that passage; the improvement phase takes the bet back, so
        such plans score as short as they are and their motions get the roadmap expansions."""
        k = self.knowledge
        if k is None:
            self._proven = True  # nothing learned, nothing guessed
            return
        if self.heuristic.knowledge is not k or not hasattr(k, "proven_only"):
            return
        view = k.proven_only()
        self._proven = True
        if view.facts == k.facts:  # nothing admitted without proof yet; none will reach the heuristic
            self.heuristic.knowledge = view
            return
        self.heuristic.knowledge = view
        self.heuristic.plans.clear()  # kept plans avoid the passages: no longer the shortest known
        self.heuristic.knowledge_changed()  # new epoch: each front state is scored again when picked
        self.stats.improve["dropped_facts"] = len(k.facts) - len(view.facts)

    def _improvement_stopped(self, end: float) -> None:
        """Which bound ended the improvement phase: `steps` (--max-steps: the result is the same
        on any machine), `exhausted` (no state left that could lead to a shorter plan), or the
        clock: `seconds` (the improvement's own) or `time-limit` (the run's)."""
        if not self._front:
            why = "exhausted"
        elif self.stats.steps >= self.opt.max_steps:
            why = "steps"
        else:  # the clock: whichever of the two ends came first
            why = "time-limit" if self._improve_end >= end else "seconds"
        self.stats.improve["stopped_by"] = why

    # --- one step ----------------------------------------------------------------------------
    def _pick(self, front: list[Node]) -> Node:
        """Best f first (ties: the deeper state, then at random), sometimes a random state; a
        state whose h predates new roadmap or blocking knowledge is re-scored before it counts."""
        while True:
            if len(front) > 1 and self.rng.random() < self.opt.state_epsilon:
                node = self.rng.choice(front)
            else:
                p = self.opt.failure_penalty
                best = min(n.f(p) for n in front)
                ties = [n for n in front if n.f(p) <= best + 1e-9]
                low_h = min(n.h for n in ties)
                node = self.rng.choice([n for n in ties if n.h <= low_h + 1e-9])
            if node.epoch == self.heuristic.epoch:
                return node
            parent = node.parent.sym if node.parent is not None else None
            node.h, node.epoch, node.next_score = self.heuristic.value(node.sym, parent), self.heuristic.epoch, None

    def _extend(self, node: Node, front: list[Node]) -> list[Node]:
        """One extend-state step; returns the new states (none, a successor, or the chain of
        states a re-instantiation re-validated)."""
        candidates, refused = [], []
        for a in self.task.applicable(node.sym):
            if a not in node.tried:
                (refused if self._proven_impossible(node, a) else candidates).append(a)
        if refused and self.knowledge is not None and self._bet_sides(node, refused):
            self.heuristic.knowledge_changed()  # scored below with what the bet tells
        scores = [1 + v for v in self.heuristic.values_after(node.sym, candidates)]
        expand = self.opt.expansion and bool(candidates or node.pending) and not self._dead(scores)
        if expand:
            # failures count for expansion when the action that failed was as good as any left:
            # the roadmaps, not the choice, are what stands in the way
            finite = [x for x in scores if math.isfinite(x)]
            base = min(finite) if finite else (node.h if math.isfinite(node.h) else 0.0)
            relevant = sum(1 for x in node.pending_scores if x <= base + 1e-9)
            candidates.append(EXPAND)
            scores.append(base + EXPANSION_BASE - EXPANSION_PER_FAILURE * relevant)
        choice = self._choose(scores)
        if choice is None:  # nothing left to try here (and no expansion to make it valid)
            node.tried.update(candidates)
            front.remove(node)
            return []
        a, score = candidates[choice], scores[choice]
        # partial expansion: the state now stands for its best action not tried yet, so that
        # its siblings are not all generated before the search looks deeper
        node.next_score = min((x for i, x in enumerate(scores) if i != choice and candidates[i] is not EXPAND),
                              default=math.inf)
        if a is EXPAND:
            self._expand(node, front)
            return []
        node.tried.add(a)
        effect = self.task.effect(a)
        self.stats.validations += 1
        outcome = self.geometry.apply(node.geo, node.sym, a, effect)
        succ = self._successor(node.sym, a, outcome)
        if succ is None and outcome.ok:
            length = f" ({outcome.motion.length:.3f} m)" if outcome.motion is not None else ""
            outcome = Outcome(False, reason=f"its trajectory{length} makes a numeric precondition false")
        if not outcome.ok:
            self.stats.validations_failed += 1
            node.failures += 1
            if isinstance(effect, Motion) and not outcome.final:
                # a roadmap expansion may give it a path: retried after one
                node.pending.append(a)
                node.pending_scores.append(score)
                if self.opt.expansion:  # keep the state in sight
                    node.next_score = min(node.next_score, score - EXPANSION_PER_FAILURE + EXPANSION_BASE)
            # else a take, a put or a symbolic action (checked at the configurations the state
            # holds), or a motion whose every goal node is blocked where it stands: its answer
            # depends on the state alone, so no expansion can change it (it neither calls for one
            # nor is retried after one)
            self.failure_reasons[(a.text(self.task.display), outcome.reason)] += 1
            if outcome.blocking and self.knowledge is not None and isinstance(effect, Motion):
                self.knowledge.observe(effect, outcome.blocking, self.geometry.sites(node.geo), node.sym)
                changed = self.knowledge.refresh()  # a proven separation: the heuristic's plans change
                # ... or a bet that the robots in the way block it where they stand
                if self.knowledge.bet(effect, outcome.blocking, node.sym) or changed:
                    self.heuristic.knowledge_changed()
            if self.opt.reinstantiation and isinstance(effect, (Motion, Compose)):
                return self._reinstantiate(node, a, effect, outcome, score)
            return []
        return [Node(succ, outcome.geo, node.g + 1, score - 1, node, a, outcome, epoch=self.heuristic.epoch)]

    def _successor(self, sym: SymbolicState, a: GroundAction, outcome: Outcome) -> SymbolicState | None:
        """The symbolic successor once geometry validated `a` (None if it did not): a numeric
        task may read the validated trajectory's length, and the action must still apply with it."""
        if not outcome.ok:
            return None
        measured = self.task.measured(a, outcome.motion.length if outcome.motion is not None else None)
        if self.task.numeric and not a.applicable(sym, measured):
            return None
        return a.apply(sym, measured)

    def _proven_impossible(self, node: Node, a: GroundAction) -> bool:
        """An action the collision rule refuses in this state whatever the geometry (a holder
        that raised its object above a stack puts it there next), or a motion that an object
        where it stands provably blocks (oracle/knowledge.py): trying it can only fail, however
        the task planner's plans happen to order their actions."""
        effect = self.task.effect(a)
        if self.geometry.refused(node.geo, effect):
            return True
        if self.knowledge is None:
            return False
        return isinstance(effect, Motion) and (self.knowledge.proven_impossible(effect, node.sym)
                                               or self.knowledge.separated_here(effect, node.geo))

    def _dead(self, scores) -> bool:
        """Whether no roadmap expansion can help here: the task planner finds no plan after any
        action, and it knows proofs only (with a bet or a narrow passage admitted unproven among
        its facts, growth may yet take one back)."""
        k = self.heuristic.knowledge
        return bool(scores) and not any(math.isfinite(x) for x in scores) and k is not None \
            and getattr(k, "settled", False)

    def _bet_sides(self, node: Node, refused) -> bool:
        """The motions refused here because an object cuts their mover off from their goal where
        it stands (`separated_here`): the knowledge bets that the mover reaches nothing on the
        far side of that object from any of its positions while it stays (`bet_side`), so that
        the task planner's plans stop sending it on through another position with nodes on both
        sides. Whether the facts changed."""
        changed = False
        for a in refused:
            m = self.task.effect(a)
            if isinstance(m, Motion) and self.knowledge.bet_side(m, node.geo):
                changed = True
        return changed

    # --- re-instantiation (paper 4.2) ------------------------------------------------------------
    def _reinstantiate(self, node: Node, a: GroundAction, m: Motion | Compose, outcome: Outcome,
                       score: float) -> list[Node]:
        """The motion (or take) `a` failed from `node`. If the instance an earlier action chose
        is at fault (another node of the mover's start position would let it pass, another grasp
        of the taker would be clear of what stands around the object, or a robot parked in the
        way could stand at another node of its position where `a` would pass, all else equal),
        validate that earlier motion again with another node of its target, then every action
        after it and `a`: the symbolic plan stays, its geometric instantiation changes. Returns
        the new chain of states (empty if none)."""
        memo = (node, a, self.geometry.version)
        if memo in self._reinstantiated:
            return []
        self._reinstantiated.add(memo)
        geo = dict(node.geo)

        def targets():  # (entity, the configurations its re-instantiated motion may end at), lazily
            starts = self.geometry.alternative_starts(node.geo, m)
            if starts:
                yield (m.robot if isinstance(m, Compose) else m.entity), frozenset(starts)
            for b in outcome.blocking:  # a robot in the way: where else in its position `a` would pass
                at = next((x[2] for x in node.sym.atoms if x[0] == "on" and x[1] == b), None)
                if at is not None and b in geo and geo[b][0] == "node":
                    parkings = self.geometry.alternative_parkings(node.geo, m, b, at, REINSTANTIATION_TRIES)
                    if parkings:
                        yield b, frozenset(parkings)

        for entity, wanted in targets():
            chain = self._revalidate(node, entity, wanted, a, score)
            if chain:
                self.stats.reinstantiations += 1
                return chain
        return []

    def _revalidate(self, node: Node, entity: str, wanted: frozenset | None, a: GroundAction,
                    score: float) -> list[Node]:
        """Give the motion that set `entity`'s current instance another target node (one whose
        configuration is in `wanted`, if given) and replay the actions after it, then `a`."""
        chain = []
        n = node
        while n is not None:
            chain.append(n)
            n = n.parent
        chain.reverse()  # root .. node
        ent, at = entity, None
        for i in range(len(chain) - 1, 0, -1):  # the latest motion that set it, through takes and puts
            eff = self.task.effect(chain[i].action)
            if isinstance(eff, Motion) and eff.entity == ent:
                at = i
                break
            if isinstance(eff, Compose) and eff.composite == ent:
                ent = eff.robot
            elif isinstance(eff, Decompose) and eff.robot == ent:
                ent = eff.composite
        if at is None:
            return []  # its instance is the initial one
        before, step = chain[at - 1], chain[at]
        motion = self.task.effect(step.action)
        cands = self.geometry.goal_instances(motion, wanted)
        used = self._instances.setdefault((before, step.action), {step.outcome.motion.nodes[-1]})
        cands -= used
        for _ in range(REINSTANTIATION_TRIES):
            if not cands:
                break
            self.stats.reinstantiation_attempts += 1
            out = self.geometry.apply(before.geo, before.sym, step.action, motion, goal_instances=frozenset(cands))
            sym = self._successor(before.sym, step.action, out)
            if sym is None:
                break
            end = out.motion.nodes[-1]
            used.add(end)
            cands.discard(end)
            new = [Node(sym, out.geo, before.g + 1, step.h, before, step.action, out, epoch=step.epoch)]
            for orig in chain[at + 1:]:
                o = self.geometry.apply(new[-1].geo, new[-1].sym, orig.action, self.task.effect(orig.action))
                sym = self._successor(new[-1].sym, orig.action, o)
                if sym is None:
                    break
                new.append(Node(sym, o.geo, new[-1].g + 1, orig.h, new[-1], orig.action, o, epoch=orig.epoch))
            else:
                last = new[-1]
                o = self.geometry.apply(last.geo, last.sym, a, self.task.effect(a))
                sym = self._successor(last.sym, a, o)
                if sym is not None:
                    new.append(Node(sym, o.geo, last.g + 1, score - 1, last, a, o, epoch=self.heuristic.epoch))
                    return new
        return []

    def _expand(self, node: Node, front: list[Node]) -> None:
        """A roadmap-expansion action: grow the roadmaps the relaxed plan of this state relies on
        where its positions are not connected; else seek a path for each motion that failed here,
        in its context (a bridge), and grow the roadmaps of those without one; then give every
        state's failed actions another chance."""
        plan = self.heuristic.plan(node.sym) or ()
        motions = [m for m in (self.task.effect(a) for a in plan) if isinstance(m, Motion)]
        failed = [m for a in node.pending if isinstance(m := self.task.effect(a), Motion)]
        if self.knowledge is not None and self.knowledge.prove_apart(motions + failed):
            # the static world alone separates the ends of some of them: no growth can help those,
            # and the task planner is told so before anything grows
            self.heuristic.knowledge_changed()
            node.tried.difference_update(node.pending)
            node.pending, node.pending_scores, node.next_score = [], [], None
            return
        grow = [m for m in motions if not self.geometry.connected(m)]
        bridged = False  # every failed motion got a path in its own context: no growth needed
        if not grow:
            best = min(node.pending_scores, default=math.inf)
            failed = list(dict.fromkeys(m for a, sc in zip(node.pending, node.pending_scores)
                                        if sc <= best + 1e-9 and isinstance(m := self.task.effect(a), Motion)))
            # where it pays first: a path for each failed motion, sought in its own context; the
            # roadmaps of those not found grow everywhere
            grow = [m for m in failed if not self.geometry.bridge(node.geo, m)]
            bridged = bool(failed) and not grow
        if not bridged:
            self.geometry.expand(grow or motions)  # none at all: every roadmap
        self.stats.expansions += 1
        self.heuristic.roadmaps_changed()
        if self.knowledge is not None and self.knowledge.refresh():  # narrow passages may now count
            self.heuristic.knowledge_changed()
        for n in front:
            if n.pending:
                n.tried.difference_update(n.pending)
                n.pending, n.pending_scores = [], []
                n.next_score = None

    def _choose(self, scores) -> int | None:
        finite = [i for i, s in enumerate(scores) if math.isfinite(s)]
        if not finite:
            return None
        best = min(scores[i] for i in finite)
        t = max(self.opt.temperature, 1e-6)
        weights = {i: math.exp(-(scores[i] - best) / t) for i in finite}
        total = sum(weights.values())
        eps = self.opt.epsilon
        probs = [(1 - eps) * weights[i] / total + eps / len(finite) for i in finite]
        r = self.rng.random() * sum(probs)
        for i, p in zip(finite, probs):
            r -= p
            if r <= 0:
                return i
        return finite[-1]
