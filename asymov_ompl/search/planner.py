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
import time
from collections import Counter
from dataclasses import dataclass, field

from ..symbolic.effects import classify
from ..symbolic.grounding import GroundAction
from ..symbolic.task import SymbolicTask
from .geometric_state import GeometricLayer, Outcome
from .heuristic import PlanLengthHeuristic
from .stats import SearchStats


@dataclass
class SearchOptions:
    max_steps: int = 5000
    time_limit_s: float = 60.0
    temperature: float = 0.3  # softmax temperature over successor scores (plan-length units)
    epsilon: float = 0.05  # share of the choice spread uniformly over all candidate actions
    state_epsilon: float = 0.05  # chance of extending a random front state instead of the best
    failure_penalty: float = 1.0  # added to a state's f per failed validation
    expansion: bool = True
    verbose: bool = False


@dataclass(eq=False)
class Node:
    sym: frozenset
    geo: tuple
    g: int
    h: float
    parent: Node | None = None
    action: GroundAction | None = None
    outcome: Outcome | None = None
    failures: int = 0
    tried: set = field(default_factory=set)
    pending: list = field(default_factory=list)  # applicable, failed validation: retry after expansion

    def f(self, penalty: float) -> float:
        return self.g + self.h + penalty * self.failures


@dataclass
class SearchResult:
    solved: bool
    steps: list[tuple[GroundAction, Outcome]]  # the plan: actions with their geometric outcome
    stats: SearchStats
    reason: str = ""  # why the search stopped without a plan
    failures: list[dict] = field(default_factory=list)  # most frequent validation failures


class HybridSearch:
    def __init__(self, task: SymbolicTask, geometry: GeometricLayer, heuristic: PlanLengthHeuristic,
                 options: SearchOptions, rng: random.Random, stats: SearchStats):
        self.task, self.geometry, self.heuristic = task, geometry, heuristic
        self.opt, self.rng, self.stats = options, rng, stats
        self.effects = {}
        self.failure_reasons: Counter = Counter()

    def effect(self, a: GroundAction):
        if a not in self.effects:
            self.effects[a] = classify(a, self.task.vocabulary)
        return self.effects[a]

    def run(self) -> SearchResult:
        t0, c0 = time.perf_counter(), time.process_time()
        root = Node(self.task.init, self.geometry.initial(), 0, self.heuristic.value(self.task.init))
        front = [root]
        seen = {(root.sym, root.geo): root}
        goal = root if self.task.is_goal(root.sym) else None
        reason = ""
        while goal is None:
            if not front:
                reason = "the search space is exhausted: no applicable action can be validated"
                break
            if self.stats.steps >= self.opt.max_steps:
                reason = f"step limit reached ({self.opt.max_steps} steps)"
                break
            if time.perf_counter() - t0 > self.opt.time_limit_s:
                reason = f"time limit reached ({self.opt.time_limit_s:g} s)"
                break
            node = self._pick(front)
            self.stats.steps += 1
            child = self._extend(node, front)
            if child is not None:
                key = (child.sym, child.geo)
                old = seen.get(key)
                if old is None or old.g > child.g:
                    seen[key] = child
                    front.append(child)
                    self.stats.states_generated += 1
                    if self.task.is_goal(child.sym):
                        goal = child
            if self.opt.verbose and self.stats.steps % 10 == 0:
                best = min(front, key=lambda n: n.h) if front else None
                print(f"step {self.stats.steps}: front {len(front)}, best h {best.h if best else '-'}, "
                      f"{time.perf_counter() - t0:.2f} s", file=__import__('sys').stderr)
        self.stats.wall_time_s = time.perf_counter() - t0
        self.stats.cpu_time_s = time.process_time() - c0
        self.stats.front_size = len(front)
        steps = []
        n = goal
        while n is not None and n.parent is not None:
            steps.append((n.action, n.outcome))
            n = n.parent
        steps.reverse()
        self.stats.plan_length = len(steps)
        fails = [{"action": a, "reason": r, "count": c} for (a, r), c in self.failure_reasons.most_common(5)]
        return SearchResult(goal is not None, steps, self.stats, reason, fails)

    # --- one step ----------------------------------------------------------------------------
    def _pick(self, front: list[Node]) -> Node:
        if len(front) > 1 and self.rng.random() < self.opt.state_epsilon:
            return self.rng.choice(front)
        p = self.opt.failure_penalty
        best = min(n.f(p) for n in front)
        ties = [n for n in front if n.f(p) <= best + 1e-9]
        low_h = min(n.h for n in ties)
        ties = [n for n in ties if n.h <= low_h + 1e-9]  # prefer the deeper of equal-f states
        return self.rng.choice(ties)

    def _extend(self, node: Node, front: list[Node]) -> Node | None:
        candidates = [a for a in self.task.applicable(node.sym) if a not in node.tried]
        if not candidates:
            front.remove(node)
            return None
        scores = []
        for a in candidates:
            succ = a.apply(node.sym)
            scores.append(1 + self.heuristic.value(succ, parent=node.sym))
        choice = self._choose(candidates, scores)
        if choice is None:  # every successor is a symbolic dead end
            node.tried.update(candidates)
            front.remove(node)
            return None
        a, score = candidates[choice], scores[choice]
        node.tried.add(a)
        effect = self.effect(a)
        self.stats.validations += 1
        outcome = self.geometry.apply(node.geo, node.sym, a, effect)
        if not outcome.ok:
            self.stats.validations_failed += 1
            node.failures += 1
            node.pending.append(a)
            self.failure_reasons[(a.text(self.task.show), outcome.reason)] += 1
            return None
        succ = a.apply(node.sym)
        return Node(succ, outcome.geo, node.g + 1, score - 1, node, a, outcome)

    def _choose(self, candidates, scores) -> int | None:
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
