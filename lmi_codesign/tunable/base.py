"""The protocol shared by every tunable block, and the parameter specification.

A tunable block is a small linear system whose state-space matrices depend on a few named real
parameters. Its *realization matrix* is

.. math::

    M(\\theta) = \\begin{bmatrix} A_K(\\theta) & B_K(\\theta) \\\\
                                  C_K(\\theta) & D_K(\\theta) \\end{bmatrix}
    \\in \\mathbb R^{(k + n_{out}) \\times (k + n_{in})},

with ``k`` states, ``n_in`` inputs (signals the block reads) and ``n_out`` outputs (signals it
drives). Every block gives ``M(theta)`` and its exact Jacobian ``dM/dtheta_i`` (an array of shape
``(p, k + n_out, k + n_in)``); blocks whose realization is affine in the parameters also give
``affine() = (M0, Ms)`` with ``M(theta) = M0 + sum_i theta_i Ms[i]`` (the form the LMI path and
Gahinet-Apkarian style synthesis need; docs: theory, "Plants, LFTs and closed loops").

Parameter names are ``"<block>.<param>"`` so that they stay unique when blocks are stacked into a
:class:`~lmi_codesign.tunable.structure.ControllerStructure`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..errors import StructureError
from ..systems import System

__all__ = ["ParameterSpec", "TunableBlock", "AffineBlock", "resolve_bounds"]


@dataclass(frozen=True)
class ParameterSpec:
    """A real tunable parameter with bounds, an initial value and a random-start scale.

    Parameters
    ----------
    name : str
        Full name ``"<block>.<param>"``.
    lower, upper : float
        Bounds (``-inf``/``inf`` for none); ``lower <= upper`` is required.
    initial : float
        Value used by the deterministic start; must lie within the bounds.
    scale : float
        Standard deviation of random starts around ``initial`` when a bound is infinite
        (with both bounds finite, random starts are uniform in ``[lower, upper]``).
    """

    name: str
    lower: float = -math.inf
    upper: float = math.inf
    initial: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        for attr in ("lower", "upper", "initial", "scale"):
            object.__setattr__(self, attr, float(getattr(self, attr)))
        if math.isnan(self.lower) or math.isnan(self.upper):
            raise StructureError(f"parameter {self.name!r}: bounds must be numbers, found "
                                 f"[{self.lower}, {self.upper}]")
        if self.lower > self.upper:
            raise StructureError(f"parameter {self.name!r}: inverted bounds: expected lower <= "
                                 f"upper, found lower = {self.lower} > upper = {self.upper}")
        if not math.isfinite(self.initial) or not self.lower <= self.initial <= self.upper:
            raise StructureError(f"parameter {self.name!r}: initial value {self.initial} is "
                                 f"not a finite number within its bounds [{self.lower}, "
                                 f"{self.upper}]")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise StructureError(f"parameter {self.name!r}: expected a positive finite "
                                 f"random-start scale, found {self.scale}")

    def random(self, rng: np.random.Generator) -> float:
        """One random value: uniform within finite bounds, else ``initial + scale * N(0, 1)``
        clipped to the bounds."""
        if math.isfinite(self.lower) and math.isfinite(self.upper):
            return float(rng.uniform(self.lower, self.upper))
        return float(np.clip(self.initial + self.scale * rng.standard_normal(), self.lower,
                             self.upper))


def resolve_bounds(block: str, local_names: Sequence[str],
                   bounds: tuple[float, float] | Mapping[str, Sequence[float]] | None,
                   initial: Mapping[str, float] | None, scale: Mapping[str, float] | float | None,
                   defaults: Mapping[str, tuple[float, float, float]] | None = None
                   ) -> tuple[ParameterSpec, ...]:
    """Build the :class:`ParameterSpec` tuple of a block from user overrides.

    Parameters
    ----------
    block : str
        Block name (the prefix of every parameter name).
    local_names : sequence of str
        The block's parameter names without the prefix.
    bounds : (lower, upper) or mapping local name -> (lower, upper), optional
        A pair applies to every parameter; a mapping to the named ones.
    initial : mapping local name -> value, optional
    scale : float or mapping local name -> float, optional
        Random-start scales.
    defaults : mapping local name -> (lower, upper, initial), optional
        Block defaults used where the user gives nothing.

    Raises
    ------
    StructureError
        For an unknown parameter name, a malformed or inverted bound, an initial value outside
        its bounds.
    """
    names = list(local_names)
    known = set(names)
    defaults = dict(defaults or {})

    def check_keys(mapping: Mapping[str, object] | None, what: str) -> dict:
        if mapping is None:
            return {}
        if not isinstance(mapping, Mapping):
            raise StructureError(f"block {block!r}: {what} must be a mapping from parameter "
                                 f"names to values, found {type(mapping).__name__}")
        unknown = [k for k in mapping if k not in known]
        if unknown:
            raise StructureError(f"block {block!r}: {what} given for unknown parameters "
                                 f"{unknown}; the block's parameters are {names}")
        return dict(mapping)

    if bounds is None:
        per_bounds: dict = {}
    elif isinstance(bounds, Mapping):
        per_bounds = check_keys(bounds, "bounds")
    else:
        per_bounds = {n: bounds for n in names}
    per_init = check_keys(initial, "initial values")
    per_scale = (check_keys(scale, "scales") if isinstance(scale, Mapping) or scale is None
                 else {n: scale for n in names})
    specs = []
    for n in names:
        lo, hi, x0 = defaults.get(n, (-math.inf, math.inf, 0.0))
        if n in per_bounds:
            b = per_bounds[n]
            try:
                lo, hi = (float(b[0]), float(b[1]))
            except (TypeError, ValueError, IndexError) as exc:
                raise StructureError(f"block {block!r}: bounds of {n!r} must be a pair "
                                     f"(lower, upper), found {b!r}") from exc
            if len(b) != 2:
                raise StructureError(f"block {block!r}: bounds of {n!r} must be a pair "
                                     f"(lower, upper), found {b!r}")
            if n not in per_init:
                x0 = min(max(x0, lo), hi)
        if n in per_init:
            x0 = float(per_init[n])
        specs.append(ParameterSpec(f"{block}.{n}", lo, hi, x0,
                                   float(per_scale.get(n, 1.0))))
    return tuple(specs)


class TunableBlock:
    """Base class of the tunable blocks (the protocol the tuning problem relies on).

    Subclasses set ``name``, ``inputs``, ``outputs``, ``n_states`` and ``parameters`` and
    implement :meth:`matrix` and :meth:`jacobian` (or, for affine blocks, derive from
    :class:`AffineBlock` and implement :meth:`affine`).
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    n_states: int
    parameters: tuple[ParameterSpec, ...]

    # ------------------------------------------------------------------ protocol
    @property
    def n_parameters(self) -> int:
        """Number of tunable parameters."""
        return len(self.parameters)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Full parameter names ``"<block>.<param>"``."""
        return tuple(p.name for p in self.parameters)

    @property
    def shape(self) -> tuple[int, int]:
        """Shape of the realization matrix ``(k + n_out, k + n_in)``."""
        return (self.n_states + len(self.outputs), self.n_states + len(self.inputs))

    def matrix(self, theta: Sequence[float]) -> np.ndarray:
        """The realization matrix ``M = [[A, B], [C, D]]`` at the block's parameters."""
        raise NotImplementedError

    def jacobian(self, theta: Sequence[float]) -> np.ndarray:
        """``dM/dtheta_i`` for every parameter, shape ``(p, k + n_out, k + n_in)``."""
        raise NotImplementedError

    def affine(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(M0, Ms)`` with ``M = M0 + sum_i theta_i Ms[i]``, or None if not affine."""
        return None

    def realize(self, theta: Sequence[float]) -> System:
        """The block as a :class:`~lmi_codesign.systems.System` (signals named)."""
        M = self.matrix(self._theta(theta))
        k = self.n_states
        return System(M[:k, :k], M[:k, k:], M[k:, :k], M[k:, k:], self.inputs, self.outputs,
                      [f"x[{i}]" for i in range(k)], self.name)

    def initial_theta(self) -> np.ndarray:
        """Initial parameter values."""
        return np.array([p.initial for p in self.parameters], dtype=float)

    def describe(self) -> str:
        """A one-line description for logs and reports."""
        return (f"{type(self).__name__} {self.name!r}: {list(self.inputs)} -> "
                f"{list(self.outputs)}, {self.n_states} states, {self.n_parameters} parameters")

    def __repr__(self) -> str:
        return self.describe()

    # ------------------------------------------------------------------ helpers
    def _theta(self, theta: Sequence[float]) -> np.ndarray:
        t = np.asarray(theta, dtype=float).reshape(-1)
        if t.size != self.n_parameters:
            raise StructureError(f"block {self.name!r}: expected {self.n_parameters} parameter "
                                 f"values {list(self.parameter_names)}, found {t.size}")
        return t


class AffineBlock(TunableBlock):
    """A block whose realization matrix is affine in its parameters.

    Subclasses implement :meth:`_affine_data` once; :meth:`matrix`, :meth:`jacobian` and
    :meth:`affine` follow from it.
    """

    def _affine_data(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def affine(self) -> tuple[np.ndarray, np.ndarray]:
        cached = getattr(self, "_affine_cache", None)
        if cached is None:
            M0, Ms = self._affine_data()
            M0 = np.array(M0, dtype=float)
            Ms = np.array(Ms, dtype=float).reshape((self.n_parameters,) + M0.shape)
            M0.setflags(write=False)
            Ms.setflags(write=False)
            cached = (M0, Ms)
            object.__setattr__(self, "_affine_cache", cached)
        return cached

    def matrix(self, theta: Sequence[float]) -> np.ndarray:
        M0, Ms = self.affine()
        t = self._theta(theta)
        if not t.size:
            return M0.copy()
        # np.tensordot(t, Ms, axes=(0, 0)) without its wrapping: the same reshapes and np.dot
        return M0 + np.dot(t.reshape(1, -1), Ms.reshape(t.size, -1)).reshape(Ms.shape[1:])

    def jacobian(self, theta: Sequence[float]) -> np.ndarray:
        self._theta(theta)
        return self.affine()[1]


def signal_tuple(block: str, what: str, names: str | Sequence[str]) -> tuple[str, ...]:
    """Normalize a signal name or a list of names; reject empty and duplicated names."""
    if isinstance(names, str):
        names = (names,)
    out = tuple(str(n) for n in names)
    if not out:
        raise StructureError(f"block {block!r}: expected at least one {what} signal, found none")
    if len(set(out)) != len(out):
        raise StructureError(f"block {block!r}: {what} signals {list(out)} contain duplicates")
    return out
