"""aSyMov's basic vocabulary (paper section 3.2), derived from the scene.

The user's PDDL declares the predicates `composed`, `belongs-to`, `has-purpose`, `connection`, `on`
and the constants `TI`, `TA`, `PL`; this module adds the position objects, the composed robots, all
fixed basic facts and the initial `on` facts, so that users write only their own symbolic facts.

Symbolic positions (`P-<robot>-<roadmap>-<property>`), one set of roadmap nodes each:
- `P-R-TI-START`, `P-R-TI-<pose>`: the robot's start and named poses (transit roadmap of R);
- `P-R-TI-TA-O-<site>`: transit nodes of R from which R grasps O placed at <site>;
- `P-R-O-TA-TI-<site>`: the same grasps as nodes of the transfer roadmap of R-O;
- `P-O-PL-<site>`: O placed at <site> (placement roadmap of O).
Grasp positions are split by placement site so that every motion has one geometric target.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError
from ..scene.model import Scene
from .pddl_io import find_line
from .schema import TRAJECTORY_LENGTH, Atom, LiftedTask

BASIC_PREDICATES = {"composed": 3, "belongs-to": 3, "has-purpose": 2, "connection": 2, "on": 2}
# A function whose values come from geometry: (trajectory-length ?p1 ?p2), in a motion from ?p1 to
# ?p2, is the length of the trajectory validated for that step (xy of the reference point, metres,
# rounded to numeric.QUANTUM); before validation, a lower bound from the roadmaps stands for it.
GEOMETRIC_FUNCTIONS = {TRAJECTORY_LENGTH: 2}
ROADMAP_TYPES = ("ti", "ta", "pl")


@dataclass(frozen=True)
class Position:
    """What a symbolic position stands for geometrically."""

    name: str  # lower-case PDDL name
    kind: str  # 'pose' | 'grasp' | 'transfer' | 'placement'
    owner: str  # PDDL name of the robot, composed robot or object whose roadmap holds it
    roadmap: str  # 'ti' | 'ta' | 'pl'
    robot: str | None = None  # scene robot name ('pose', 'grasp', 'transfer')
    obj: str | None = None  # scene object name ('grasp', 'transfer', 'placement')
    site: str | None = None  # scene placement name ('grasp', 'transfer', 'placement')
    pose: str | None = None  # 'start' or a scene pose name ('pose')


@dataclass
class Vocabulary:
    positions: dict[str, Position]
    composed: dict[str, tuple[str, str]]  # composed robot PDDL name -> (robot, object) PDDL names
    entity_of: dict[str, str]  # PDDL name -> scene name (robots and objects)
    facts: set[Atom]  # fixed basic facts
    initial_on: set[Atom]
    new_objects: dict[str, str]  # name -> PDDL type, to add to the problem's objects

    def position(self, name: str) -> Position:
        return self.positions[name]


def position_name(*parts: str) -> str:
    return "-".join(("p",) + parts).lower()


def derive(scene: Scene, task: LiftedTask) -> Vocabulary:
    _check_domain(task)
    pos_type = _param_type(task, "belongs-to", 0)
    robot_type = _param_type(task, "composed", 0)
    positions: dict[str, Position] = {}
    facts: set[Atom] = set()
    composed: dict[str, tuple[str, str]] = {}
    entity_of: dict[str, str] = {}
    initial_on: set[Atom] = set()

    def link(kind: str, name: str, pddl: str, key: str) -> str:
        low = pddl.lower()
        if low not in task.objects:
            raise InputError(f"scene {kind} '{name}' is linked to PDDL object '{pddl}', which "
                             f"{task.problem_file.name} does not declare", file=scene.path, key=key,
                             line=scene.lines.get(key))
        want = _param_type(task, "composed", 1 if kind == "robot" else 2)  # (composed ?rc ?r ?o)
        if not task.is_subtype(task.objects[low], want):
            raise InputError(f"PDDL object '{pddl}' has type '{task.objects[low]}', but a scene {kind} needs "
                             f"type '{want}'", file=task.problem_file, line=find_line(task.problem_text, pddl))
        entity_of[low] = name
        return low

    def purpose(p: str, key: str) -> str:
        low = p.lower()
        if low not in task.objects:
            raise InputError(f"purpose '{p}' is not a PDDL object: declare it in {task.problem_file.name} "
                             f"(type '{_param_type(task, 'has-purpose', 1)}')", file=scene.path, key=key,
                             line=scene.lines.get(key))
        return low

    sources: dict[str, str] = {}  # derived name -> the scene entry it comes from

    def claim(name: str, key: str) -> None:
        """Names are joined with '-', which scene names may contain: two entries must not give one."""
        if sources.get(name, key) != key:
            raise InputError(f"the derived name '{name.upper()}' comes from both {sources[name]} and {key} (names "
                             f"are joined with '-'): rename one of them", file=scene.path, key=key,
                             line=scene.lines.get(key))
        sources[name] = key

    def add(pos: Position, purposes=(), key: str = ""):
        claim(pos.name, key)
        positions[pos.name] = pos
        facts.add(("belongs-to", pos.name, pos.owner, pos.roadmap))
        for p in purposes:
            facts.add(("has-purpose", pos.name, purpose(p, key)))

    robots = {r.name: link("robot", r.name, r.pddl_name, f"robots.{r.name}") for r in scene.robots}
    objects = {o.name: link("object", o.name, o.pddl_name, f"objects.{o.name}") for o in scene.objects}
    for r in scene.robots:
        rp = robots[r.name]
        start = Position(position_name(rp, "ti", "start"), "pose", rp, "ti", robot=r.name, pose="start")
        add(start, r.start_purposes, f"robots.{r.name}")
        initial_on.add(("on", rp, start.name))
    for pose in scene.poses:
        rp = robots[pose.robot]
        add(Position(position_name(rp, "ti", pose.name), "pose", rp, "ti", robot=pose.robot, pose=pose.name),
            pose.purposes, f"poses.{pose.name}")
    for o in scene.objects:
        op = objects[o.name]
        for site in scene.placements_for(o.name):
            add(Position(position_name(op, "pl", site.name), "placement", op, "pl", obj=o.name, site=site.name),
                site.purposes, f"placements.{site.name}")
        initial_on.add(("on", op, position_name(op, "pl", o.initial)))
    for r in scene.robots:
        for o in scene.objects:
            if scene.grasp(r.name, o.name) is None:
                continue
            rp, op = robots[r.name], objects[o.name]
            rc = f"{rp}-{op}"
            if rc in task.objects:
                raise InputError(f"'{rc}' names the composition of {r.name} and {o.name}; rename the PDDL "
                                 f"object that uses this name", file=task.problem_file,
                                 line=find_line(task.problem_text, rc))
            claim(rc, f"grasps.{r.name}.{o.name}")
            composed[rc] = (rp, op)
            entity_of[rc] = f"{r.name}+{o.name}"
            facts.add(("composed", rc, rp, op))
            for site in scene.placements_for(o.name):
                g = Position(position_name(rp, "ti", "ta", op, site.name), "grasp", rp, "ti",
                             robot=r.name, obj=o.name, site=site.name)
                t = Position(position_name(rp, op, "ta", "ti", site.name), "transfer", rc, "ta",
                             robot=r.name, obj=o.name, site=site.name)
                add(g, key=f"grasps.{r.name}.{o.name}")
                add(t, key=f"grasps.{r.name}.{o.name}")
                pl = position_name(op, "pl", site.name)
                for a, b in ((g.name, t.name), (t.name, pl)):
                    facts |= {("connection", a, b), ("connection", b, a)}
    new_objects = {p: pos_type for p in positions}
    new_objects.update({rc: robot_type for rc in composed})
    for name in new_objects:
        if name in task.objects:
            raise InputError(f"'{name}' is a position name derived from the scene; rename that PDDL object",
                             file=task.problem_file, line=find_line(task.problem_text, name))
    return Vocabulary(positions, composed, entity_of, facts, initial_on, new_objects)


def _param_type(task: LiftedTask, pred: str, i: int) -> str:
    return task.predicates[pred][i][1]


def _check_domain(task: LiftedTask) -> None:
    for pred, arity in BASIC_PREDICATES.items():
        if pred not in task.predicates:
            raise InputError(f"the basic predicate ({pred} ...) with {arity} arguments must be declared "
                             f"(see docs/pddl-vocabulary.md)", file=task.domain_file,
                             line=find_line(task.domain_text, ":predicates"))
        if len(task.predicates[pred]) != arity:
            raise InputError(f"the basic predicate '{pred}' takes {arity} arguments, declared with "
                             f"{len(task.predicates[pred])}", file=task.domain_file,
                             line=find_line(task.domain_text, pred))
    for c in ROADMAP_TYPES:
        if c not in task.constants:
            raise InputError(f"the domain must declare the roadmap-type constant {c.upper()} in :constants",
                             file=task.domain_file, line=find_line(task.domain_text, ":constants"))
    for f, arity in GEOMETRIC_FUNCTIONS.items():
        if f in task.functions and len(task.functions[f]) != arity:
            raise InputError(f"the geometric function '{f}' takes {arity} arguments (two positions), declared "
                             f"with {len(task.functions[f])}", file=task.domain_file, line=find_line(task.domain_text, f))
        for a in task.actions:
            if any(e.fluent[1] == f for e in a.num_eff):
                raise InputError(f"action {task.names.show(a.name)}: '{f}' is measured by geometry; an effect "
                                 f"cannot change it", file=task.domain_file, line=find_line(task.domain_text, a.name))
    derived = set(BASIC_PREDICATES)
    for atom in task.init:
        if atom[0] in derived:
            raise InputError(f"({' '.join(task.names.show(a) for a in atom)}) is a basic fact: aSyMov derives "
                             f"all '{atom[0]}' facts from the scene; remove it", file=task.problem_file,
                             line=find_line(task.problem_text, atom[0]))
