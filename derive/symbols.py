"""The primitives of a model declaration: coordinate, velocity and acceleration symbols, parameters, rotations.

Below :mod:`underact.derive.spec` (whose references and actuators carry parameters) and :mod:`underact.derive.model`
(which re-exports them); a model file reaches them as ``from underact import coordinates, parameter, …``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


def coordinates(names: str) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """Real symbols for generalised coordinates and their velocities (``<name>_dot``)."""
    q = tuple(sp.symbols(names, real=True, seq=True))
    qd = tuple(sp.Symbol(f"{s.name}_dot", real=True) for s in q)
    return q, qd


def velocity_of(s: sp.Symbol) -> sp.Symbol:
    """The velocity symbol that :func:`coordinates` pairs with ``s``."""
    return sp.Symbol(f"{s.name}_dot", real=True)


def acceleration_of(s: sp.Symbol) -> sp.Symbol:
    """The acceleration symbol the engine uses for ``s`` (``<name>_ddot``)."""
    return sp.Symbol(f"{s.name}_ddot", real=True)


def rotation(phi: sp.Expr) -> sp.Matrix:
    """Planar rotation matrix R(φ) (seed 001 eq. 2)."""
    return sp.Matrix([[sp.cos(phi), -sp.sin(phi)], [sp.sin(phi), sp.cos(phi)]])


@dataclass(frozen=True)
class Parameter:
    """A named physical parameter with its default value, unit and meaning.

    ``value`` is a number, or an expression in other parameters (``J_F = m_F l_F²/12``); ``source`` says where the
    value comes from (the paper's section, or why it was chosen where the paper gives none).
    """

    symbol: sp.Symbol
    value: float | sp.Expr
    unit: str
    meaning: str
    source: str = ""


def parameter(name: str, value: float | sp.Expr, unit: str, meaning: str, source: str = "", *,
              positive: bool = True) -> Parameter:
    """A real parameter symbol (positive unless told otherwise) with its metadata."""
    sym = sp.Symbol(name, positive=True) if positive else sp.Symbol(name, real=True)
    return Parameter(sym, value, unit, meaning, source)
