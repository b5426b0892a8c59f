"""All the search sees of geometry: a geometry oracle (the role OMPL's `base` plays for its
planners). The search asks it for the initial instantiation, to validate an action's geometric
effect in a context, for other instances of a motion's ends (re-instantiation), whether the
roadmaps connect two positions, and to grow the roadmaps; it never touches a roadmap itself.
asymov_ompl/oracle/ implements it on OMPL roadmaps and coal; tests/test_search_core.py on a
handful of scripted nodes.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

from ..symbolic.effects import Compose, GeometricEffect, Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.state import SymbolicState

Geo = tuple  # a hashable geometric instantiation: sorted ((entity, value), ...)
Config = tuple[float, ...]  # one configuration of a mover, whatever its space


@dataclass(frozen=True)
class MotionRecord:
    entity: str  # PDDL name of the robot or composed robot
    roadmap: str  # 'ti' | 'ta'
    roadmap_key: str
    nodes: tuple[int, ...]
    path: object  # (K, dim) array: the dense trajectory
    length: float = 0.0  # metres: what a numeric task reads as (trajectory-length from to)


@dataclass(frozen=True)
class Outcome:
    ok: bool
    geo: Geo | None = None
    reason: str = ""
    motion: MotionRecord | None = None
    blocking: tuple[str, ...] = ()  # objects or robots found in the way
    # a failure no roadmap expansion can change: it depends on the state alone (every node of the
    # motion's target position is blocked by the bodies around it: expansion adds no node to a position)
    final: bool = False


class GeometryOracle(Protocol):
    version: int  # bumped whenever the roadmaps grow: answers may change

    def initial(self) -> Geo: ...

    def apply(self, geo: Geo, sym: SymbolicState, action: GroundAction, effect: GeometricEffect,
              goal_instances: frozenset[int] | None = None) -> Outcome:
        """Validate the effect in the context `geo`; a motion may be told to end at one of
        `goal_instances` only (re-instantiation)."""

    def refused(self, geo: Geo, effect: GeometricEffect) -> str:
        """Why the collision rule refuses the effect in `geo` whatever the geometry ('' if not)."""

    def alternative_starts(self, geo: Geo, effect: Motion | Compose) -> list[Config]:
        """Configurations the mover's current instance (a take: its robot's) could have had
        instead (same position), from which the motion or take would be valid in this context."""

    def alternative_parkings(self, geo: Geo, effect: Motion | Compose, blocker: str, position: str,
                             wanted: int) -> list[Config]:
        """Configurations of `blocker`, a robot in the way standing at `position`, at other
        instances of that position where the motion or take would be valid in this context, all
        else as it is (at most `wanted`; none if it fails even with the blocker gone)."""

    def goal_instances(self, motion: Motion, configs: Iterable[Config] | None = None) -> set[int]:
        """The instances of the motion's target position, or those of them at `configs`."""

    def connected(self, motion: Motion) -> bool:
        """Whether the mover's roadmap connects the motion's ends at all (no context)."""

    def all_connected(self) -> bool:
        """True only if `connected` holds for every motion of the task (a quick sufficient test,
        once per version: False means "ask per motion")."""

    def length_bound(self, motion: Motion) -> float:
        """A lower bound on the length of any trajectory the motion can be given."""

    def expand(self, motions: Iterable[Motion]) -> None:
        """Grow the roadmaps of these motions' movers."""

    def bridge(self, geo: Geo, motion: Motion) -> bool:
        """Expansion for one motion that failed in `geo`: seek a path for it in that context and
        add it to the mover's roadmap; whether one was found."""

    def sites(self, geo: Geo) -> dict[str, str]:
        """Where each placed object stands in `geo`: {object: placement site}."""

    def counters(self) -> dict[str, float]:
        """connectivities_explored, collision_checks, collision_time_s, roadmap_time_s."""


class Knowledge(Protocol):
    """What geometric validation has taught about the relaxed problem (asymov_ompl/oracle/
    knowledge.py): facts for the task planner, and motions proven impossible where they stand."""

    facts: frozenset  # (asymov-blocked ...) atoms for the task planner
    blocked: dict  # (entity, p1, p2) -> the `on` atoms that block that motion
    apart: frozenset  # (entity, p1, p2) of the motions whose ends no roadmap joins, with fixed roadmaps
    version: int

    def observe(self, motion: Motion, blockers: tuple[str, ...], sites: dict[str, str],
                state: SymbolicState | None = None) -> None:
        """A motion failed with these objects (at these sites) or robots (where `state` has them)
        in the way."""

    def bet(self, motion: Motion, blockers: tuple[str, ...], state: SymbolicState) -> bool:
        """The motion failed with these robots in the way: tell the task planner it stays blocked
        while they stand where `state` has them (not proven); whether the facts changed."""

    def refresh(self) -> bool:
        """Prove what the new observations separate; whether the facts changed."""

    def proven_impossible(self, motion: Motion, state: SymbolicState) -> bool: ...

    def separated_here(self, motion: Motion, geo: Geo) -> bool:
        """Whether an object where it stands in `geo` provably separates the mover, where it is,
        from the motion's goal (a proof, as proven_impossible's)."""
        ...

    def bet_side(self, motion: Motion, geo: Geo) -> bool:
        """The motion is separated where its mover stands (separated_here): tell the task planner
        that the mover reaches nothing on the far side of that object while it stays (not
        proven); whether the facts changed."""

    def prove_apart(self, motions) -> bool:
        """Those of the motions whose ends the static world alone provably separates become
        impossible for good (`apart`); whether the facts changed."""

    settled: bool  # every fact a proof: no plan from a state then means none ever

    def allows(self, motion: Motion, state: SymbolicState) -> bool: ...

    def depends(self, motion: Motion) -> object:
        """What `allows(motion, ·)` reads of the knowledge (hashable): equal values, equal answers."""

    def restricted(self) -> set[tuple[str, str, str]]:
        """The motions (entity, p1, p2) that `allows` refuses in some state."""

    def constraints(self) -> dict[str, list[str]]:
        """Preconditions (PDDL text) to add to the motion schemas of the task planner's domain."""

    def proven_only(self) -> "Knowledge":
        """The same knowledge without what was admitted unproven (the improvement phase's view)."""

    def predicates(self) -> tuple[str, ...]:
        """The declarations of the facts' predicates."""
