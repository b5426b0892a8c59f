"""Counters of a search, counted from its start (the paper's Table 1 columns and more)."""
from __future__ import annotations

import resource
import time
from dataclasses import asdict, dataclass, field


def process_cpu_s() -> float:
    """CPU seconds of this process and of its finished children (a task planner run as a
    subprocess), so that a search's CPU figure includes its task planner wherever it runs."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


@dataclass
class SearchStats:
    cpu_time_s: float = 0.0  # CPU time of the search, task planner included (roadmap precomputation excluded)
    wall_time_s: float = 0.0
    steps: int = 0  # calls of extend-state
    connectivities_explored: int = 0  # distinct (roadmap, start, target, context) path questions
    plan_length: int = 0
    heuristic_calls: int = 0  # real task-planner calls
    heuristic_evaluations: int = 0
    heuristic_repairs: int = 0
    heuristic_time_s: float = 0.0  # wall time of plan-length evaluations (task-planner calls, repairs)
    task_planner_time_s: float = 0.0  # wall time inside the task planner's calls
    heuristic_cpu_s: float = 0.0  # CPU time of the same, the task planner's included
    expansions: int = 0  # roadmap-expansion actions
    bridges: int = 0  # ... of which paths sought for one failed motion in its context (roadmaps/bridge.py)
    bridges_found: int = 0  # ... and found (added to the roadmap)
    validations: int = 0
    validations_failed: int = 0
    reinstantiations: int = 0  # failed motions made valid by another instance of an earlier target
    reinstantiation_attempts: int = 0  # earlier motions re-validated with another target node
    collision_checks: int = 0
    collision_bounded: int = 0  # ... of which answered by a clearance bound (no coal)
    collision_time_s: float = 0.0
    roadmap_time_s: float = 0.0  # growing roadmaps (precompute + during search)
    roadmap_growth_s: float = 0.0  # ... of which during the search (expansions, bridges; inside cpu_time_s)
    roadmap_nodes: dict[str, int] = field(default_factory=dict)
    states_generated: int = 0
    front_size: int = 0
    # anytime improvement (--improve): the first and the final plan's length and when they came
    # (docs/plan-format.md, stats); None, and left out of the document, when it is off
    improve: dict | None = None

    def as_dict(self) -> dict:
        d = asdict(self)
        if d["improve"] is None:
            del d["improve"]
        return d
