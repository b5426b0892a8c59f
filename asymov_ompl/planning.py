"""One planner run from files to a checked plan: the pipeline the command line and `bench` share.

inputs (scene, PDDL) -> symbolic task + roadmaps -> hybrid search -> plan -> independent validation.
"""
from __future__ import annotations

import gc
import random
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .checker.validate import load_inputs, validate_plan
from .plan.plan_io import annotate_numeric, plan_document, plan_steps
from .plan.schedule import schedule_plan
from .roadmaps.roadmap import set_seed
from .roadmaps.context import ObjectContacts
from .roadmaps.roadmap_set import RoadmapSet, TimeLimitReached
from .scene.loader import load_scene
from .oracle.knowledge import GeometricKnowledge
from .oracle.layer import GeometricLayer
from .search.heuristic import PlanLengthHeuristic
from .search.planner import HybridSearch, SearchOptions
from .search.stats import SearchStats
from .symbolic.taskplanners import DEFAULT_BACKEND, RUN_OPTIONS, open_task_planner, platform_name
from .symbolic.task import load_task


@dataclass
class PlanOptions:
    seed: int = 0
    time_limit_s: float = 60.0
    max_steps: int = 5000
    task_planner: str = DEFAULT_BACKEND
    task_planner_options: dict | None = None  # None: RUN_OPTIONS of that backend
    max_states: int | None = None  # state-space's bound (auto's too); None: MAX_STATES
    roadmap_cache: str | None = "auto"  # 'auto': beside the scene; None: no cache; else a folder
    precompute: bool | None = None  # None: the scene's planner.precompute
    expansion: bool | None = None  # None: the scene's planner.expansion
    reinstantiation: bool = True
    verbose: bool = False
    validate: bool = True
    postprocess: bool = True
    improve_s: float = 0.0  # anytime improvement after the first plan, seconds (0: off; docs/search.md)
    on_improve: Callable[[int, int, float], None] | None = None  # told each shorter plan: (old, new, s)


@dataclass
class PlanRun:
    solved: bool
    document: dict  # the JSON plan document
    scene: object = None
    task: object = None
    reason: str = ""
    failures: list = field(default_factory=list)
    validation: object | None = None  # ValidationReport of the found plan


def cache_dir_for(scene_path: Path, option: str | None) -> Path | None:
    if option is None:
        return None
    if option == "auto":
        return scene_path.parent / ".asymov-cache"
    return Path(option)


def _inputs(domain, problem, scene_path, opt: PlanOptions, backend_options, planner, precompute, expansion) -> dict:
    """The plan document's `inputs`: what a run is reproduced from (and which backend ran, why)."""
    choice = planner.choice if planner.switched is None else f"{planner.choice}; switched: {planner.switched}"
    explored = getattr(planner.backend, "explored", None)
    if explored is not None and planner.choice.startswith("auto"):
        choice += f" of {explored:,} reachable states"
    return {"domain": str(domain), "problem": str(problem), "scene": str(scene_path), "seed": opt.seed,
            "task_planner": opt.task_planner, "task_planner_options": backend_options,
            **({} if opt.max_states is None else {"max_states": opt.max_states}),
            "task_planner_runs": f"{planner.name}: {planner.backend.binary}", "task_planner_choice": choice,
            "platform": platform_name(), "precompute": precompute,
            "expansion": expansion, "reinstantiation": opt.reinstantiation, "postprocess": opt.postprocess}


class _Collector:
    """Python's cycle collector over one run. Making the inputs and the roadmaps creates objects
    by the hundred thousand that all live through the run, and each full pass of the collector
    walks all of them: it is paused while they are made (GHTP-5: 116-164 ms of its passes went to
    reading, grounding and loading, benchmarks/README.md), then what exists is frozen (kept out of
    its passes) and it resumes for the search and what follows; the run's end thaws it. A caller
    that froze objects of its own keeps them frozen, and then nothing of the run is frozen."""

    def __enter__(self) -> _Collector:
        self.enabled = gc.isenabled()
        self.owns_freeze = gc.get_freeze_count() == 0  # (thawing would thaw the caller's too)
        gc.disable()
        return self

    def settle(self) -> None:
        """The long-lived objects are made: freeze them, resume collecting."""
        if self.owns_freeze:
            gc.freeze()
        if self.enabled:
            gc.enable()

    def __exit__(self, *exc) -> None:
        if self.owns_freeze:
            gc.unfreeze()
        if self.enabled:
            gc.enable()


def run_plan(domain: str | Path, problem: str | Path, scene_path: str | Path, opt: PlanOptions) -> PlanRun:
    with _Collector() as collector:
        return _run_plan(domain, problem, scene_path, opt, collector)


def _run_plan(domain: str | Path, problem: str | Path, scene_path: str | Path, opt: PlanOptions,
              collector: _Collector) -> PlanRun:
    t_start = time.perf_counter()
    set_seed(opt.seed + 1)  # OMPL ignores a seed of 0; must precede every OMPL sampler
    rng = random.Random(opt.seed)
    scene_path = Path(scene_path)
    phases: dict[str, float] = {}  # wall seconds per phase of the run (stats.phases_s)
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        phases[name] = phases.get(name, 0.0) + now - clock
        clock = now

    scene = load_scene(scene_path)
    task = load_task(domain, problem, scene)
    precompute = scene.planner.precompute if opt.precompute is None else opt.precompute
    expansion = scene.planner.expansion if opt.expansion is None else opt.expansion
    backend_options = RUN_OPTIONS.get(opt.task_planner, {}) if opt.task_planner_options is None \
        else opt.task_planner_options
    planner = open_task_planner(opt.task_planner, task, opt.max_states, **backend_options)
    lap("inputs")
    try:
        stats = SearchStats()
        roadmaps = RoadmapSet(scene, task.vocabulary, opt.seed, cache_dir_for(scene_path, opt.roadmap_cache))
        roadmaps.deadline = t_start + opt.time_limit_s  # the limit covers the roadmaps and the search
        try:
            roadmaps.build(precompute)
        except TimeLimitReached as e:
            reason = f"time limit reached ({opt.time_limit_s:g} s) {e}"
            lap("roadmaps")
            stats.roadmap_time_s = phases["roadmaps"]  # (the time spent building them before the limit)
            st = stats.as_dict()
            st.update(total_time_s=time.perf_counter() - t_start, phases_s=dict(phases))
            doc = plan_document(False, [], st, _inputs(domain, problem, scene_path, opt, backend_options,
                                                                    planner, precompute, expansion),
                                {"reason": reason, "failures": []})
            return PlanRun(False, doc, scene, task, reason)
        stats.roadmap_time_s = roadmaps.build_time_s
        lap("roadmaps")
        # the inputs, the grounded task and the roadmaps live through the run: kept out of the
        # collector's full passes, which walked all of them (GHTP-5's state graph: 390 ms to
        # build frozen against 450 ms, benchmarks/README.md)
        collector.settle()
        ctx = ObjectContacts(roadmaps, scene)
        geometry = GeometricLayer(scene, task, roadmaps, ctx)
        knowledge = GeometricKnowledge(task, roadmaps, fixed_roadmaps=not expansion)
        heuristic = PlanLengthHeuristic(task, planner, geometry, knowledge)
        search = HybridSearch(task, geometry, heuristic,
                              SearchOptions(max_steps=opt.max_steps, time_limit_s=opt.time_limit_s,
                                            deadline=roadmaps.deadline, expansion=expansion, reinstantiation=opt.reinstantiation,
                                            verbose=opt.verbose, improve_s=opt.improve_s,
                                            on_improve=opt.on_improve), rng, stats, knowledge)
        result = search.run()
    finally:
        planner.close()
    lap("search")
    stats.heuristic_calls = planner.calls
    stats.heuristic_evaluations = heuristic.evaluations
    stats.heuristic_repairs = heuristic.repairs
    stats.heuristic_time_s = heuristic.time_s
    stats.heuristic_cpu_s = heuristic.cpu_s
    stats.task_planner_time_s = planner.time_s + planner.prepare_s
    stats.roadmap_nodes = roadmaps.sizes()
    steps = plan_steps(result, task) if result.solved else []
    st = stats.as_dict()
    st["total_time_s"] = time.perf_counter() - t_start
    st["roadmaps_from_cache"] = sorted(roadmaps.loaded_from_cache)
    inputs = _inputs(domain, problem, scene_path, opt, backend_options, planner, precompute, expansion)
    extra = {}
    if not result.solved:
        extra = {"reason": result.reason, "failures": result.failures}
    doc = plan_document(result.solved, steps, st, inputs, extra)
    # the independent validator reads the input files itself (parsed and lifted, not grounded)
    check = load_inputs(domain, problem, scene) if result.solved and (opt.postprocess or opt.validate) else None
    lap("validator_inputs")
    if result.solved and opt.postprocess:
        from .plan.postprocess import postprocess

        doc, pp = postprocess(doc, task, scene, roadmaps, check)
        doc["stats"].update({k: pp[k] for k in ("plan_length_before", "path_length_before", "path_length_after")})
        lap("postprocess")
    if result.solved:
        annotate_numeric(doc, task, joints=any(r.arm is not None for r in scene.robots))
        schedule_plan(doc, task, scene)
        lap("schedule")
    run = PlanRun(result.solved, doc, scene, task, result.reason, result.failures)
    if result.solved and opt.validate:
        run.validation = validate_plan(doc, check)
        if not run.validation.valid and doc["schedule"]["parallel"]:
            # the plan one action at a time is valid whenever the sequential replay is
            why = run.validation.violations[0].message
            schedule_plan(doc, task, scene, parallel=False)
            doc["schedule"]["note"] = f"the parallel schedule failed validation: {why}"
            run.validation = validate_plan(doc, check)
        lap("validation")
    doc["stats"]["phases_s"] = {k: round(v, 6) for k, v in phases.items()}
    doc["stats"]["total_time_s"] = time.perf_counter() - t_start
    return run
