"""Grounding by relaxed reachability: the semi-naive rounds find exactly what joining everything
again each round finds; and what it finds is exactly what a plain grounder finds."""
import gc
import importlib.util
import itertools
from collections import defaultdict

import pytest

from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic import grounding as G
from asymov_ompl.symbolic.pddl_io import parse_domain, parse_problem
from asymov_ompl.symbolic.schema import lift
from asymov_ompl.symbolic.task import load_task
from asymov_ompl.symbolic.vocabulary import GEOMETRIC_FUNCTIONS
from support import DOMAIN, PROBLEM, ROOT


def naive(task, init):
    """Every schema joined against the whole index, round after round, until nothing is new."""
    index = G._Index()
    for a in init:
        index.add(a)
    fluents = G.fluent_predicates(task)
    static = {a for a in init if a[0] not in fluents}
    found = set()
    while True:
        new = set()
        for schema in task.actions:
            for b in list(G._bindings(schema, task, index, static, fluents)):
                key = (schema.name,) + tuple(b[v] for v, _ in schema.params)
                if key not in found:
                    new.add(key)
                    for lit in schema.add:
                        index.add(G._subst(lit, b))
        if not new:
            return found
        found |= new


def test_semi_naive_rounds_find_every_reachable_action():
    for problem, scene in ((PROBLEM, ROOT / "domains/ghtp3/scene-3.yaml"),
                           (ROOT / "domains/passing/problem.pddl", ROOT / "domains/passing/scene.yaml")):
        domain = DOMAIN if scene.parent.name == "ghtp3" else ROOT / "domains/doorway/domain.pddl"
        task = load_task(domain, problem, load_scene(scene))
        init = set(task.init.atoms) | set(task.static)
        actions, _ = G.ground(task.lifted, init)
        assert {(a.name,) + a.args for a in actions} == naive(task.lifted, init)
        assert len(actions) == len(task.actions) > 0


# --- the grounding against a plain grounder ------------------------------------------------------
# What the grounder must return is defined by the ground actions alone: the least fixpoint of
# "the actions valid where the initial atoms and the actions' add effects lead". The check below
# needs no join order, index or round of the grounder: (1) the actions are exactly those a plain
# grounder finds valid in init + their adds (a fixpoint: none missing, none extra, every part of
# each one as the plain substitution writes it, sorted by name and arguments); (2) each one is
# reached from init, applying them relaxed (the least fixpoint: nothing circular).

def _benchmark():
    """benchmarks/grounding.py, whose CASES (the shipped domains) the tests ground too."""
    spec = importlib.util.spec_from_file_location("grounding_benchmark", ROOT / "benchmarks" / "grounding.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CASES = _benchmark().CASES


def atom_of(lit, b):
    return (lit.pred,) + tuple(b.get(a, a) for a in lit.args)


def unify(lit, atom, b):
    """`b` extended so that `lit` is `atom`, or None."""
    if len(atom) != len(lit.args) + 1:
        return None
    new = dict(b)
    for a, v in zip(lit.args, atom[1:]):
        if (new.setdefault(a, v) != v) if a.startswith("?") else (a != v):
            return None
    return new


def candidates(schema, task, reached):
    """Bindings under which each positive precondition is some reached atom (one literal after
    the other, against every atom of its predicate; any order finds the same, the most bound
    first is faster), the other parameters over all objects of their types."""
    by_pred = defaultdict(list)
    for atom in reached:
        by_pred[atom[0]].append(atom)
    left = [l for l in schema.pre if l.positive and l.pred != "="]
    partial = [{}]
    while left and partial:
        lit = max(left, key=lambda l: sum(not a.startswith("?") or a in partial[0] for a in l.args))
        left.remove(lit)
        if all(not a.startswith("?") or a in partial[0] for a in lit.args):  # a test: no need to scan
            partial = [b for b in partial if atom_of(lit, b) in reached]
        else:
            partial = [n for b in partial for atom in by_pred[lit.pred] if (n := unify(lit, atom, b)) is not None]
    for b in partial if not left else ():
        free = [v for v, _ in schema.params if v not in b]
        for values in itertools.product(*(task.objects_of(t) for v, t in schema.params if v in free)):
            yield {**b, **dict(zip(free, values))}


def holds(lit, b, reached, static, fluents):
    """A precondition, relaxed: a negative fluent one always holds."""
    if lit.pred == "=":
        x, y = (b.get(a, a) for a in lit.args)
        return (x == y) == lit.positive
    if lit.positive:
        return atom_of(lit, b) in reached
    return lit.pred in fluents or atom_of(lit, b) not in static


def plain_actions(task, reached, static, measured):
    """Every action valid in `reached` (types, all preconditions, a numeric part that can hold),
    as the tuple of its parts, sorted by name and arguments."""
    fluents = G.fluent_predicates(task)
    keep = G.fluent_functions(task) | set(measured)
    out = {}
    for schema in task.actions:
        types = {v: set(task.objects_of(t)) for v, t in schema.params}
        for b in candidates(schema, task, reached):
            if not all(b[v] in types[v] for v in types) or \
                    not all(holds(l, b, reached, static, fluents) for l in schema.pre):
                continue
            numeric = G._numeric_parts(schema, b, task, keep) if schema.num_pre or schema.num_eff else ((), ())
            if numeric is None:
                continue
            args = tuple(b[v] for v, _ in schema.params)
            out[(schema.name,) + args] = (
                schema.name, args,
                frozenset(atom_of(l, b) for l in schema.pre if l.positive and l.pred in fluents),
                frozenset(atom_of(l, b) for l in schema.pre if not l.positive and l.pred in fluents),
                frozenset(atom_of(l, b) for l in schema.add), frozenset(atom_of(l, b) for l in schema.delete),
                *numeric, tuple(sorted({f for f in G._read_fluents(numeric) if f[0] in measured})))
    return [out[k] for k in sorted(out)]


def parts(a):
    return (a.name, a.args, a.pre, a.pre_neg, a.add, a.delete, a.num_pre, a.num_eff, a.geometric)


def check_least_fixpoint(task, init, measured=frozenset()):
    actions, static = G.ground(task, init, measured)
    fluents = G.fluent_predicates(task)
    assert static == {a for a in init if a[0] not in fluents}
    reached = set(init) | {x for a in actions for x in a.add}
    assert [parts(a) for a in actions] == plain_actions(task, reached, static, measured)  # (1)
    seen, left = set(init), list(actions)  # (2): static preconditions hold in init, by (1)
    while left:
        now, left = [a for a in left if a.pre <= seen], [a for a in left if not a.pre <= seen]
        assert now, f"not reached from init: {[a.text() for a in left[:3]]}"
        seen |= {x for a in now for x in a.add}
    return actions


@pytest.mark.parametrize("case", sorted(CASES))
def test_shipped_domains_ground_to_the_least_fixpoint(case):
    domain, problem, scene = CASES[case]
    task = load_task(domain, problem, load_scene(scene))
    lt = task.lifted
    measured = frozenset(f for f in GEOMETRIC_FUNCTIONS if f in lt.functions)  # as load_task
    actions = check_least_fixpoint(lt, set(task.init.atoms) | set(task.static), measured)
    assert [parts(a) for a in actions] == [parts(a) for a in task.actions]


EDGE_DOMAIN = """(define (domain edge) (:requirements :strips :typing :negative-preconditions :equality)
 (:types place thing - object box - thing)
 (:constants home dock - place)
 (:predicates (at ?t - thing ?p - place) (link ?a ?b - place) (blocked ?p - place) (ready)
              (marked ?t - thing) (loop ?a ?b - place) (seen ?p - place))
 (:action go :parameters (?t - thing ?a ?b - place)
  :precondition (and (at ?t ?a) (link ?a ?b) (not (blocked ?b)) (not (= ?a ?b)) (not (marked ?t)))
  :effect (and (not (at ?t ?a)) (at ?t ?b)))
 (:action stay :parameters (?t - box ?a - place)
  :precondition (and (at ?t ?a) (loop ?a ?a) (ready)) :effect (marked ?t))
 (:action wake :parameters (?t - thing ?x - place)
  :precondition (and (at ?t home) (= ?x home) (link home dock)) :effect (and (ready) (seen ?x)))
 (:action look :parameters (?t - box ?p - place)
  :precondition (and (marked ?t) (not (blocked home))) :effect (seen ?p))
 (:action stuck :parameters (?t - thing)
  :precondition (and (at ?t dock) (blocked home)) :effect (ready)))
"""
EDGE_PROBLEM = """(define (problem e) (:domain edge) (:objects a b c d - place t1 - thing b1 - box)
 (:init (at t1 a) (at b1 home) (link a b) (link b c) (link c a) (link home a) (link a a)
        (link c d) (link a dock) (link home dock) (blocked d) (loop a a) (loop b c))
 (:goal (seen d)))
"""


def test_edge_cases_ground_to_the_least_fixpoint(tmp_path):
    """Constants in literals and in an equality, a literal with one variable twice, a static
    negative precondition (and a fluent one, relaxed away), a parameter no precondition binds,
    a 0-ary predicate, a subtype, an action that can never apply, one that needs two rounds."""
    d, p = tmp_path / "d.pddl", tmp_path / "p.pddl"
    d.write_text(EDGE_DOMAIN)
    p.write_text(EDGE_PROBLEM)
    (dd, dt), (pp, pt) = parse_domain(d), parse_problem(p)
    task = lift(dd, dt, d, pp, pt, p)
    actions = check_least_fixpoint(task, set(task.init))
    names = {(a.name,) + a.args for a in actions}
    assert ("stay", "b1", "a") in names and ("stay", "t1", "a") not in names  # a box, (loop a a)
    assert ("look", "b1", "d") in names  # ?p bound by no precondition: every place
    assert not any(n[0] == "stuck" for n in names)  # (blocked home) is never true
    assert not any(n[:1] == ("go",) and n[3] == "d" for n in names)  # (blocked d)
    assert {n for n in names if n[0] == "wake"} == {("wake", "b1", "home")}  # t1 never gets home


def test_grounding_leaves_the_garbage_collector_as_it_was():
    task = load_task(DOMAIN, PROBLEM, load_scene(ROOT / "domains/ghtp3/scene-1.yaml")).lifted
    for enabled in (True, False):
        (gc.enable if enabled else gc.disable)()
        try:
            G.ground(task, set(task.init))
            assert gc.isenabled() == enabled
        finally:
            gc.enable()
