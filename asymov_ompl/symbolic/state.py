"""The symbolic state: the true fluent atoms and the values of the numeric fluents.

Immutable and hashable; two states are equal when their atoms and their (exact, see numeric.py)
values are. Static atoms and static function values are not in it: they live in the task.
"""
from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Mapping

from .numeric import Fluent

Atom = tuple[str, ...]


class SymbolicState:
    __slots__ = ("atoms", "values", "_hash", "_map")

    def __init__(self, atoms: Iterable[Atom] = frozenset(), values: Mapping[Fluent, Fraction] | Iterable = ()):
        self.atoms: frozenset[Atom] = atoms if isinstance(atoms, frozenset) else frozenset(atoms)
        items = values.items() if isinstance(values, Mapping) else values
        self.values: tuple[tuple[Fluent, Fraction], ...] = tuple(sorted(items))
        self._hash = hash((self.atoms, self.values))
        self._map: dict | None = None

    @property
    def value_map(self) -> dict[Fluent, Fraction]:
        if self._map is None:
            self._map = dict(self.values)
        return self._map

    def value(self, fluent: Fluent) -> Fraction | None:
        return self.value_map.get(fluent)

    def with_atoms(self, atoms: frozenset[Atom]) -> SymbolicState:
        s = SymbolicState.__new__(SymbolicState)
        s.atoms, s.values, s._map = atoms, self.values, self._map
        s._hash = hash((atoms, self.values))
        return s

    def __contains__(self, atom) -> bool:
        return atom in self.atoms

    def __eq__(self, other) -> bool:
        return (isinstance(other, SymbolicState) and self._hash == other._hash
                and self.atoms == other.atoms and self.values == other.values)

    def __hash__(self) -> int:
        return self._hash

    def __repr__(self) -> str:
        vals = ", ".join(f"{' '.join(f)}={v}" for f, v in self.values)
        return f"SymbolicState({len(self.atoms)} atoms{'; ' + vals if vals else ''})"
