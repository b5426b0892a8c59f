"""The validator's own derivation of aSyMov's basic vocabulary from the scene.

Written from docs/pddl-vocabulary.md ("What the planner derives from the scene") and the scene
format (docs/scene-format.md: `pddl` names, placements' `objects`, grasp families), not from the
planner's symbolic/vocabulary.py: a mistake in one derivation then shows up as a difference,
which tests/test_checker_vocabulary.py looks for on every shipped instance. It reads only the
scene model and the lifted task (the file readers the validator shares with the planner).

What is derived, for the scene's robots R, objects O, placements (sites) s and named poses:
- compositions `R-O`, one for each (robot, object) pair a grasp family of R lists (the scene
  loader allows a pair in one family only), with `(composed R-O R O)`;
- positions, each with `(belongs-to P owner roadmap)`:
  `P-R-TI-START` and `P-R-TI-<pose>` (owner R, TI; kind 'pose'),
  `P-O-PL-<s>` (owner O, PL; kind 'placement'),
  `P-R-TI-TA-O-<s>` (owner R, TI; kind 'grasp') and `P-R-O-TA-TI-<s>` (owner R-O, TA; kind
  'transfer') for every composition R-O and every site s of O,
  with `(connection grasp transfer)`, `(connection transfer placement)`, both ways;
- `(has-purpose P purpose)` for the start's, the pose's and the site's purposes;
- the initial state `(on R P-R-TI-START)`, `(on O P-O-PL-<initial>)`;
- the new PDDL objects: positions of `belongs-to`'s first argument type, compositions of
  `composed`'s first argument type.

Where the documentation is silent or ambiguous, this reading was chosen (the planner reads it
the same way unless said otherwise; tests/test_checker_vocabulary.py pins the differences):
1. Spelling. Derived names are lower case (the lifted task's names are; PDDL ignores case), the
   documentation writes them upper case. `R` and `O` inside them are the robot's and object's
   PDDL names (their `pddl` key), `<pose>` and `<site>` the scene names of the pose and the
   placement (which have no `pddl` key).
2. Robots and objects are not derived: the problem must declare their PDDL objects. The type an
   object's PDDL object needs is that of `composed`'s third argument (the documentation says so);
   a robot's is taken here from `composed`'s *second* argument, where the robot stands in
   `(composed R-O R O)`. The planner checks a robot against the first argument's type instead
   (the same type in every shipped domain).
3. Sites. `<s>` ranges over the placements that allow O (a placement's or stack's `objects`; all
   objects when absent), for placement and for grasp positions alike.
4. Purposes. Only pose and placement positions get purposes (`has-purpose`); grasp and transfer
   positions get none, although the table's "the position's pose or site" could be read to give
   them their site's. A purpose must be a PDDL object of the problem; its type is not checked.
5. Name clashes. Names are joined with '-', which scene names may contain, so two different
   derivations can give one name (robot `a-b` holding `c`, robot `a` holding `b-c`; a pose named
   `ta-o-s` and the grasp of `o` at `s`). The documentation does not say what happens; here it is
   an input error naming both, as a derived name that the problem or domain already declares is.
6. Basic facts in the problem: every atom of the five basic predicates in :init is refused
   ("Writing a basic fact in the problem is an error"), `on` included.

Also checked, as the documentation states: the five basic predicates are declared with their
arities, the constants TI TA PL exist, and `trajectory-length` (when declared) takes two
arguments, has no :init value and is changed by no effect.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError
from ..scene.model import Scene
from ..symbolic.pddl_io import find_line
from ..symbolic.schema import Atom, LiftedTask

# docs/pddl-vocabulary.md: "any parameter names, these arities"
ARITY = (("composed", 3), ("belongs-to", 3), ("has-purpose", 2), ("connection", 2), ("on", 2))
TI, TA, PL = "ti", "ta", "pl"  # the roadmap-type constants, as the lifted task spells them
MEASURED = {"trajectory-length": 2}  # functions whose values geometry measures


@dataclass(frozen=True)
class Position:
    """One derived symbolic position and what it stands for in the scene."""

    name: str  # PDDL name (lower case)
    kind: str  # 'pose' | 'placement' | 'grasp' | 'transfer'
    owner: str  # PDDL name of the robot, composition or object whose roadmap it is in
    roadmap: str  # 'ti' | 'ta' | 'pl'
    robot: str | None = None  # scene name of the robot ('pose', 'grasp', 'transfer')
    obj: str | None = None  # scene name of the object ('placement', 'grasp', 'transfer')
    site: str | None = None  # scene name of the placement ('placement', 'grasp', 'transfer')
    pose: str | None = None  # 'start', or the scene name of a named pose ('pose')


@dataclass
class Vocabulary:
    """Everything the validator needs of the derived vocabulary."""

    positions: dict[str, Position]
    composed: dict[str, tuple[str, str]]  # composition -> (robot, object), PDDL names
    entity_of: dict[str, str]  # PDDL name of a robot or an object -> its scene name
    facts: set[Atom]  # composed, belongs-to, has-purpose, connection
    initial_on: set[Atom]
    new_objects: dict[str, str]  # derived PDDL object -> its type

    def position(self, name: str) -> Position:
        return self.positions[name]


def derive(scene: Scene, task: LiftedTask) -> Vocabulary:
    """The basic vocabulary of `scene` for `task` (not modified); bad input is an InputError."""
    _check_declarations(task)
    return _Derivation(scene, task).run()


def _pname(*parts: str) -> str:
    return "p-" + "-".join(p.lower() for p in parts)


def _arg_type(task: LiftedTask, predicate: str, index: int) -> str:
    return task.predicates[predicate][index][1]


def _show(task: LiftedTask, atom: tuple[str, ...]) -> str:
    return "(" + " ".join(task.names.show(x) for x in atom) + ")"


def _check_declarations(task: LiftedTask) -> None:
    """What the domain must declare, and what the problem must not write."""
    dom, dtext = task.domain_file, task.domain_text
    for pred, n in ARITY:
        declared = task.predicates.get(pred)
        if declared is None:
            raise InputError(f"the basic predicate ({pred} ...) with {n} arguments must be declared "
                             f"(see docs/pddl-vocabulary.md)", file=dom, line=find_line(dtext, ":predicates"))
        if len(declared) != n:
            raise InputError(f"the basic predicate '{pred}' takes {n} arguments, declared with {len(declared)}",
                             file=dom, line=find_line(dtext, pred))
    for c in (TI, TA, PL):
        if c not in task.constants:
            raise InputError(f"the domain must declare the roadmap-type constant {c.upper()} in :constants",
                             file=dom, line=find_line(dtext, ":constants"))
    for f, n in MEASURED.items():
        if f not in task.functions:
            continue
        if len(task.functions[f]) != n:
            raise InputError(f"the geometric function '{f}' takes {n} arguments (two positions), declared "
                             f"with {len(task.functions[f])}", file=dom, line=find_line(dtext, f))
        given = sorted(k for k in task.init_values if k[0] == f)
        if given:
            raise InputError(f"{_show(task, given[0])} is measured by geometry (docs/pddl-vocabulary.md); "
                             f"remove its value from :init", file=task.problem_file,
                             line=find_line(task.problem_text, f))
        for a in task.actions:
            if any(e.fluent[1] == f for e in a.num_eff):
                raise InputError(f"action {task.names.show(a.name)}: '{f}' is measured by geometry; an "
                                 f"effect cannot change it", file=dom, line=find_line(dtext, a.name))
    basic = {pred for pred, _ in ARITY}
    written = sorted(atom for atom in task.init if atom[0] in basic)
    if written:
        atom = written[0]
        raise InputError(f"{_show(task, atom)} is a basic fact: aSyMov derives all '{atom[0]}' facts from "
                         f"the scene; remove it", file=task.problem_file, line=find_line(task.problem_text, atom[0]))


class _Derivation:
    def __init__(self, scene: Scene, task: LiftedTask):
        self.scene, self.task = scene, task
        self.positions: dict[str, Position] = {}
        self.composed: dict[str, tuple[str, str]] = {}
        self.facts: set[Atom] = set()
        self.origin: dict[str, str] = {}  # derived name -> what it was derived from (for clashes)

    # --- errors ---------------------------------------------------------------------------------
    def scene_error(self, message: str, key: str) -> InputError:
        return InputError(message, file=self.scene.path, key=key, line=self.scene.lines.get(key))

    def claim(self, name: str, what: str) -> None:
        """`name` is derived for `what`; no other derivation may give it."""
        if name in self.origin:
            raise InputError(f"'{name.upper()}' is derived twice from the scene, as {self.origin[name]} and as "
                             f"{what}: rename a robot, object, placement or pose so that the names differ "
                             f"(docs/pddl-vocabulary.md)", file=self.scene.path)
        self.origin[name] = what

    # --- the scene's entities in PDDL -------------------------------------------------------------
    def pddl_object(self, kind: str, name: str, pddl: str, want: str) -> str:
        """The PDDL object a scene robot or object is linked to: declared, with a fitting type."""
        task, key = self.task, f"{kind}s.{name}"
        obj = pddl.lower()
        have = task.objects.get(obj)
        if have is None:
            raise self.scene_error(f"scene {kind} '{name}' is linked to PDDL object '{pddl}', which "
                                   f"{task.problem_file.name} does not declare", key)
        if not task.is_subtype(have, want):
            raise InputError(f"PDDL object '{pddl}' has type '{have}', but a scene {kind} needs type '{want}'",
                             file=task.problem_file, line=find_line(task.problem_text, pddl))
        return obj

    def purposes(self, position: str, names, key: str) -> None:
        for p in names:
            low = p.lower()
            if low not in self.task.objects:
                raise self.scene_error(f"purpose '{p}' is not a PDDL object: declare it in "
                                       f"{self.task.problem_file.name} (type "
                                       f"'{_arg_type(self.task, 'has-purpose', 1)}')", key)
            self.facts.add(("has-purpose", position, low))

    def position(self, p: Position, what: str) -> Position:
        self.claim(p.name, what)
        self.positions[p.name] = p
        self.facts.add(("belongs-to", p.name, p.owner, p.roadmap))
        return p

    def connect(self, a: str, b: str) -> None:
        self.facts.add(("connection", a, b))
        self.facts.add(("connection", b, a))

    # --- the derivation -------------------------------------------------------------------------
    def run(self) -> Vocabulary:
        scene, task = self.scene, self.task
        robot_type, obj_type = _arg_type(task, "composed", 1), _arg_type(task, "composed", 2)
        robot = {r.name: self.pddl_object("robot", r.name, r.pddl_name, robot_type) for r in scene.robots}
        obj = {o.name: self.pddl_object("object", o.name, o.pddl_name, obj_type) for o in scene.objects}
        entity_of = {pddl: name for name, pddl in robot.items()}
        entity_of.update({pddl: name for name, pddl in obj.items()})
        initial_on: set[Atom] = set()
        sites = {o.name: [s for s in scene.placements if s.objects is None or o.name in s.objects]
                 for o in scene.objects}

        for r in scene.robots:  # start: owner R, roadmap TI
            R = robot[r.name]
            start = self.position(Position(_pname(R, TI, "start"), "pose", R, TI, robot=r.name, pose="start"),
                                  f"the start of robot {r.name}")
            self.purposes(start.name, r.start_purposes, f"robots.{r.name}")
            initial_on.add(("on", R, start.name))
        for pose in scene.poses:  # named poses of their robot
            R = robot[pose.robot]
            p = self.position(Position(_pname(R, TI, pose.name), "pose", R, TI, robot=pose.robot, pose=pose.name),
                              f"pose {pose.name} of robot {pose.robot}")
            self.purposes(p.name, pose.purposes, f"poses.{pose.name}")
        for o in scene.objects:  # placements: owner O, roadmap PL
            O = obj[o.name]
            for s in sites[o.name]:
                p = self.position(Position(_pname(O, PL, s.name), "placement", O, PL, obj=o.name, site=s.name),
                                  f"object {o.name} placed at {s.name}")
                self.purposes(p.name, s.purposes, f"placements.{s.name}")
            initial_on.add(("on", O, _pname(O, PL, o.initial)))
        for family in scene.grasps:  # compositions, and their grasps split by site
            R = robot[family.robot]
            for oname in family.objects:
                O = obj[oname]
                rc = f"{R}-{O}"
                self.claim(rc, f"the composition of robot {family.robot} and object {oname}")
                self.composed[rc] = (R, O)
                self.facts.add(("composed", rc, R, O))
                for s in sites[oname]:
                    where = f"robot {family.robot} grasping object {oname} at {s.name}"
                    g = self.position(Position(_pname(R, TI, TA, O, s.name), "grasp", R, TI,
                                               robot=family.robot, obj=oname, site=s.name), where + " (TI)")
                    t = self.position(Position(_pname(R, O, TA, TI, s.name), "transfer", rc, TA,
                                               robot=family.robot, obj=oname, site=s.name), where + " (TA)")
                    self.connect(g.name, t.name)
                    self.connect(t.name, _pname(O, PL, s.name))

        new_objects = {name: _arg_type(task, "belongs-to", 0) for name in self.positions}
        new_objects.update({rc: _arg_type(task, "composed", 0) for rc in self.composed})
        for name in self.origin:  # in derivation order: the first clash is reported
            if name in task.objects:
                if name in task.constants:
                    file, text = task.domain_file, task.domain_text
                else:
                    file, text = task.problem_file, task.problem_text
                if name in self.composed:
                    r, o = self.composed[name]
                    message = (f"'{name}' names the composition of {entity_of[r]} and {entity_of[o]}; rename the "
                               f"PDDL object that uses this name")
                else:
                    message = f"'{name}' is a position name derived from the scene; rename that PDDL object"
                raise InputError(message, file=file, line=find_line(text, name))
        return Vocabulary(self.positions, self.composed, entity_of, self.facts, initial_on, new_objects)
