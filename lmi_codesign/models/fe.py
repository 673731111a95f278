"""Planar bar + Euler-Bernoulli beam finite elements with consistent mass.

Each node carries the three planar degrees of freedom ``(u, v, phi)``: axial displacement,
transverse displacement and rotation (counter-clockwise). An element of length ``l`` uses a
linear bar interpolation for ``u`` and Hermite cubics for ``(v, phi)``, with the standard
stiffness and *consistent* mass matrices (e.g. M. Géradin, D. Rixen, *Mechanical Vibrations*,
Wiley, 3rd ed. 2015, sec. 5.3; the same matrices appear in D. Alazard's
``TwoPort_NElementsBeamTyRz.m``, see :doc:`/titop`):

.. math::

    K_e^{bar} = \\frac{EA}{l}\\begin{bmatrix}1&-1\\\\-1&1\\end{bmatrix},\\quad
    M_e^{bar} = \\frac{\\rho A l}{6}\\begin{bmatrix}2&1\\\\1&2\\end{bmatrix},

    K_e^{b} = \\frac{EI}{l^3}\\begin{bmatrix}12&6l&-12&6l\\\\6l&4l^2&-6l&2l^2\\\\
    -12&-6l&12&-6l\\\\6l&2l^2&-6l&4l^2\\end{bmatrix},\\quad
    M_e^{b} = \\frac{\\rho A l}{420}\\begin{bmatrix}156&22l&54&-13l\\\\22l&4l^2&13l&-3l^2\\\\
    54&13l&156&-22l\\\\-13l&-3l^2&-22l&4l^2\\end{bmatrix}.

This module also holds :class:`FrameModel`, a small *monolithic* planar FE model (beams at any
angle, rigid bodies, point masses, rigid links, clamps). It does not use component modes and is
the independent reference against which the TITOP assemblies are validated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..tolerances import TINY
from .tolerances import EIG_SHIFT_RATIO, NODE_LOOKUP_RTOL, RIGID_EIG_RTOL

__all__ = [
    "BeamSection",
    "BeamMesh",
    "element_matrices",
    "planar_rotation",
    "FrameModel",
    "natural_frequencies",
]

#: Relative distance below which a breakpoint is merged with an existing node.
_NODE_MERGE_RTOL = 1e-9


def _positive(value: float, what: str, where: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{where}: {what} must be a positive number, found {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise ModelError(f"{where}: {what} must be positive and finite, found {v}")
    return v


@dataclass(frozen=True)
class BeamSection:
    """Cross-section data of a beam element.

    Parameters
    ----------
    EA : float
        Axial stiffness [N].
    EI : float
        Bending stiffness [N m^2].
    mass_per_length : float
        Linear mass density ``rho A`` [kg/m].
    """

    EA: float
    EI: float
    mass_per_length: float

    def __post_init__(self) -> None:
        for name in ("EA", "EI", "mass_per_length"):
            object.__setattr__(self, name, _positive(getattr(self, name), name, "beam section"))

    def plus(self, dEA: float = 0.0, dEI: float = 0.0, dmass: float = 0.0) -> "BeamSection":
        """A section with added stiffness/mass (e.g. a bonded piezo patch)."""
        return BeamSection(self.EA + dEA, self.EI + dEI, self.mass_per_length + dmass)


def element_matrices(length: float, section: BeamSection) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass (6 x 6) of a planar beam element in its local frame.

    DOF order ``[u1, v1, phi1, u2, v2, phi2]``. Returns ``(K, M)``.
    """
    l = _positive(length, "element length", "beam element")
    EA, EI, m = section.EA, section.EI, section.mass_per_length
    K = np.zeros((6, 6))
    M = np.zeros((6, 6))
    ax = [0, 3]
    bd = [1, 2, 4, 5]
    K[np.ix_(ax, ax)] = EA / l * np.array([[1.0, -1.0], [-1.0, 1.0]])
    M[np.ix_(ax, ax)] = m * l / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    K[np.ix_(bd, bd)] = EI / l**3 * np.array([[12.0, 6 * l, -12.0, 6 * l],
                                              [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                                              [-12.0, -6 * l, 12.0, -6 * l],
                                              [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    M[np.ix_(bd, bd)] = m * l / 420.0 * np.array([[156.0, 22 * l, 54.0, -13 * l],
                                                  [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                                  [54.0, 13 * l, 156.0, -22 * l],
                                                  [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    return K, M


def planar_rotation(angle: float) -> np.ndarray:
    """``R(alpha) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]``: local-to-global for ``(x, y, theta)``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class BeamMesh:
    """A straight beam along its local x axis: node abscissae and one section per element.

    Build it with :meth:`uniform`; ``nodes`` start at 0 and increase strictly.
    """

    nodes: tuple[float, ...]
    sections: tuple[BeamSection, ...]

    def __post_init__(self) -> None:
        x = np.asarray(self.nodes, dtype=float)
        if x.ndim != 1 or x.size < 2:
            raise ModelError(f"beam mesh: expected at least 2 nodes, found {x.size}")
        if abs(x[0]) > 0 or np.any(np.diff(x) <= 0):
            raise ModelError("beam mesh: node abscissae must start at 0 and increase strictly")
        if len(self.sections) != x.size - 1:
            raise ModelError(f"beam mesh: expected {x.size - 1} element sections, found "
                             f"{len(self.sections)}")

    @classmethod
    def uniform(cls, length: float, section: BeamSection, n_elements: int,
                breakpoints: Sequence[float] = (),
                overlays: Sequence[tuple[float, float, float, float, float]] = ()) -> "BeamMesh":
        """A mesh of ``n_elements`` equal elements, refined so every breakpoint is a node.

        Parameters
        ----------
        length : float
            Beam length [m].
        section : BeamSection
            Base section.
        n_elements : int
            Number of equal elements before refinement (>= 1).
        breakpoints : sequence of float
            Abscissae that must be nodes (e.g. piezo patch ends); merged with an existing node
            when closer than ``1e-9 * length``.
        overlays : sequence of ``(x1, x2, dEA, dEI, dmass)``
            Stiffness/mass added to the elements lying in ``[x1, x2]`` (whose ends must be
            breakpoints).
        """
        L = _positive(length, "length", "beam mesh")
        if int(n_elements) != n_elements or n_elements < 1:
            raise ModelError(f"beam mesh: expected a positive integer number of elements, found "
                             f"{n_elements!r}")
        x = list(np.linspace(0.0, L, int(n_elements) + 1))
        tol = _NODE_MERGE_RTOL * L
        for b in breakpoints:
            b = float(b)
            if not -tol <= b <= L + tol:
                raise ModelError(f"beam mesh: breakpoint {b} m is outside the beam [0, {L}] m")
            if min(abs(b - xi) for xi in x) > tol:
                x.append(b)
        x = np.sort(np.asarray(x))
        for b in breakpoints:  # snap nodes exactly onto breakpoints
            x[int(np.argmin(np.abs(x - b)))] = min(max(float(b), 0.0), L)
        secs = []
        for a, b in zip(x[:-1], x[1:]):
            sec = section
            mid = 0.5 * (a + b)
            for (x1, x2, dEA, dEI, dm) in overlays:
                if x1 - tol <= mid <= x2 + tol:
                    sec = sec.plus(dEA, dEI, dm)
            secs.append(sec)
        return cls(tuple(float(v) for v in x), tuple(secs))

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def length(self) -> float:
        return float(self.nodes[-1])

    def node_at(self, x: float) -> int:
        """Index of the node at abscissa ``x`` (raises :class:`ModelError` if there is none)."""
        xs = np.asarray(self.nodes)
        k = int(np.argmin(np.abs(xs - x)))
        if abs(xs[k] - x) > NODE_LOOKUP_RTOL * max(self.length, 1.0):
            raise ModelError(f"beam mesh: no node at x = {x} m (nearest {xs[k]} m)")
        return k

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Global ``(K, M)`` of the free beam, DOFs ``[u0, v0, phi0, u1, ...]`` (local frame)."""
        n = 3 * self.n_nodes
        K = np.zeros((n, n))
        M = np.zeros((n, n))
        for e, sec in enumerate(self.sections):
            Ke, Me = element_matrices(self.nodes[e + 1] - self.nodes[e], sec)
            idx = slice(3 * e, 3 * e + 6)
            K[idx, idx] += Ke
            M[idx, idx] += Me
        return K, M

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(sum(s.mass_per_length * (b - a) for s, a, b in
                         zip(self.sections, self.nodes[:-1], self.nodes[1:])))


def natural_frequencies(K: np.ndarray, M: np.ndarray, *, count: int | None = None,
                        ) -> tuple[np.ndarray, int]:
    """Undamped natural frequencies [Hz] of ``K x = w^2 M x`` and the number of rigid modes.

    The problem is solved in shift-inverted form, ``M x = mu (K + sigma M) x`` with
    ``w^2 = 1/mu - sigma`` and ``sigma = 1e-6 s`` (:data:`~.tolerances.EIG_SHIFT_RATIO`),
    ``s = max diag(K)/diag(M)``: the low modes
    (the ones of interest) then come with a small *relative* error even when ``K`` is singular
    (free-floating structure) and badly scaled (stiff axial DOFs), which the direct form does
    not give (``~1e-7`` relative on the ELMO model). Eigenvalues with ``|w^2| <= 1e-9 sigma``
    (:data:`~.tolerances.RIGID_EIG_RTOL`) count as rigid-body modes and are removed. With
    ``count``, only the ``count`` lowest
    eigenvalues are computed. Returns ``(frequencies_hz ascending, n_rigid)``.
    """
    scale = float(np.max(np.abs(np.diag(K)) / np.maximum(np.abs(np.diag(M)), TINY)))
    sigma = EIG_SHIFT_RATIO * max(scale, TINY)
    Ks = K + sigma * M
    n = K.shape[0]
    if count is None:
        mu = sla.eigh(M, Ks, eigvals_only=True)
    else:
        k = min(int(count), n)
        mu = sla.eigh(M, Ks, eigvals_only=True, subset_by_index=[n - k, n - 1])
    lam = np.sort(1.0 / mu - sigma)
    rigid = np.abs(lam) <= RIGID_EIG_RTOL * sigma
    flex = lam[~rigid]
    if np.any(flex < 0):
        raise ModelError(f"FE model: negative eigenvalue {flex[0]:.3g} (indefinite stiffness)")
    return np.sqrt(flex) / (2 * np.pi), int(np.count_nonzero(rigid))


@dataclass(eq=False)
class FrameModel:
    """Monolithic planar FE model: nodes, beams at any angle, rigid bodies, links, clamps.

    Every node has global DOFs ``(x, y, theta)``. A rigid body is a node carrying
    ``diag(m, m, J)`` at its centre of mass; other nodes can be rigidly linked to it
    (``u_node = tau(r) u_body``, :doc:`/titop`). Beams are meshes placed from a start node
    at an angle; consecutive beams sharing a node are welded (continuous).

    This is the *reference* model for validating TITOP assemblies: it assembles the physical
    mass and stiffness matrices directly (no component modes, no ports).
    """

    positions: list[np.ndarray] = field(default_factory=list)
    _K: dict = field(default_factory=dict)
    _M: dict = field(default_factory=dict)
    _links: dict = field(default_factory=dict)
    _fixed: set = field(default_factory=set)

    def add_node(self, position: Sequence[float]) -> int:
        """Add a free node at a global position; returns its index."""
        self.positions.append(np.asarray(position, dtype=float).reshape(2))
        return len(self.positions) - 1

    def _add(self, store: dict, nodes: Sequence[int], mat: np.ndarray) -> None:
        for a, na in enumerate(nodes):
            for b, nb in enumerate(nodes):
                blk = mat[3 * a:3 * a + 3, 3 * b:3 * b + 3]
                store[(na, nb)] = store.get((na, nb), 0.0) + blk

    def add_mass(self, node: int, mass_matrix: np.ndarray) -> None:
        """Add a 3 x 3 mass matrix (global frame) at a node."""
        self._add(self._M, [node], np.asarray(mass_matrix, dtype=float))

    def add_rigid_body(self, mass: float, inertia: float, position: Sequence[float]) -> int:
        """A rigid body with ``diag(m, m, J)`` at its centre of mass; returns its node."""
        k = self.add_node(position)
        self.add_mass(k, np.diag([mass, mass, inertia]))
        return k

    def link(self, node: int, body: int) -> None:
        """Rigidly link ``node`` to the node ``body`` (``u_node = tau u_body``)."""
        if node in self._links or node == body:
            raise ModelError(f"frame model: node {node} is already linked or is the body itself")
        self._links[node] = body

    def fix(self, node: int) -> None:
        """Clamp a node (all three DOFs zero)."""
        self._fixed.add(node)

    def add_beam(self, start: int, angle: float, mesh: BeamMesh) -> list[int]:
        """Place a beam mesh from node ``start`` at ``angle`` (rad); returns its node indices."""
        R = planar_rotation(angle)
        origin = self.positions[start]
        nodes = [start]
        for xk in mesh.nodes[1:]:
            nodes.append(self.add_node(origin + R[:2, :2] @ np.array([xk, 0.0])))
        T = np.kron(np.eye(2), R.T)  # global -> local for one element
        for e, sec in enumerate(mesh.sections):
            Ke, Me = element_matrices(mesh.nodes[e + 1] - mesh.nodes[e], sec)
            self._add(self._K, nodes[e:e + 2], T.T @ Ke @ T)
            self._add(self._M, nodes[e:e + 2], T.T @ Me @ T)
        return nodes

    # ------------------------------------------------------------------ assembly
    def _transform(self) -> tuple[np.ndarray, list[int]]:
        n = len(self.positions)
        free = [k for k in range(n) if k not in self._links and k not in self._fixed]
        col = {k: i for i, k in enumerate(free)}
        T = np.zeros((3 * n, 3 * len(free)))
        for k in range(n):
            if k in self._fixed:
                continue
            if k in self._links:
                b = self._links[k]
                if b in self._links:
                    raise ModelError("frame model: chained rigid links are not supported")
                if b in self._fixed:
                    continue
                r = self.positions[k] - self.positions[b]
                tau = np.array([[1.0, 0.0, -r[1]], [0.0, 1.0, r[0]], [0.0, 0.0, 1.0]])
                T[3 * k:3 * k + 3, 3 * col[b]:3 * col[b] + 3] = tau
            else:
                T[3 * k:3 * k + 3, 3 * col[k]:3 * col[k] + 3] = np.eye(3)
        return T, free

    def _full(self, store: dict) -> np.ndarray:
        n = len(self.positions)
        A = np.zeros((3 * n, 3 * n))
        for (a, b), blk in store.items():
            A[3 * a:3 * a + 3, 3 * b:3 * b + 3] += blk
        return A

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K, M, T)`` on the independent DOFs, with ``u_all = T u_independent``."""
        T, _ = self._transform()
        K = T.T @ self._full(self._K) @ T
        M = T.T @ self._full(self._M) @ T
        return 0.5 * (K + K.T), 0.5 * (M + M.T), T

    def dof(self, node: int, component: int) -> int:
        """Row of ``u_all`` for a node DOF (0: x, 1: y, 2: theta)."""
        return 3 * node + component

    def frequencies(self, count: int | None = None) -> tuple[np.ndarray, int]:
        """Undamped natural frequencies [Hz] and the number of rigid-body modes.

        ``count`` limits the computation to the lowest ``count`` eigenvalues (rigid included).
        """
        K, M, _ = self.matrices()
        return natural_frequencies(K, M, count=count)
