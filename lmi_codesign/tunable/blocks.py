"""Tunable blocks: static gain (with structure mask), PI, PD, PID, fixed-order state space, plant
parameter.

Conventions. Every block maps the signals it reads (``inputs``) to the signals it drives
(``outputs``) with the sign written here: ``u = K(s) e`` (no hidden minus sign; negative
feedback is a matter of the gains' signs or of the plant's sign convention). The realization
matrix of each block is ``M = [[A, B], [C, D]]`` (see :mod:`lmi_codesign.tunable.base`).

PID family (the parallel form of Astrom & Hagglund, "Advanced PID control", ISA 2006, sec. 3.2,
with a first-order filter on the derivative term, as in MATLAB's ``pid(Kp, Ki, Kd, Tf)``):

.. math::

    K(s) = k_p + \\frac{k_i}{s} + \\frac{k_d\\, s}{\\tau s + 1},

realized with the integrator state ``x_i' = e`` and the filter state
``x_f' = (e - x_f)/\\tau``: ``u = k_i x_i + (k_d/\\tau)(e - x_f) + k_p e``. With ``tau`` fixed
the realization is affine in ``(k_p, k_i, k_d)``; with ``tau`` tunable it is rational in ``tau``
and the Jacobian is computed analytically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ..errors import StructureError
from ..plants import PlantParameter
from ..systems import System
from .base import AffineBlock, ParameterSpec, TunableBlock, resolve_bounds, signal_tuple

__all__ = ["StaticGain", "PI", "PD", "PID", "StateSpaceBlock", "PlantParameterBlock"]

#: Default search range of a tuned derivative-filter time constant: three decades either side
#: of the given ``tau`` (a range, not a tolerance; ``tau_bounds`` overrides it).
_TAU_LOW = 1e-3
_TAU_HIGH = 1e3


def _check_name(name: str) -> str:
    name = str(name)
    if not name or "." in name or any(c.isspace() for c in name):
        raise StructureError(f"block name {name!r}: expected a non-empty name without dots or "
                             "spaces (parameters are addressed as '<block>.<param>')")
    return name


# ====================================================================== static gain
@dataclass(frozen=True, eq=False, repr=False)
class StaticGain(AffineBlock):
    """A static gain ``u = K e`` with an optional structure mask.

    Parameters
    ----------
    name : str
    inputs, outputs : sequence of str
        Signals read (``n_in``) and driven (``n_out``).
    mask : array_like of bool, shape (n_out, n_in), optional
        Entries that are tuned (True) or held at their initial value (False). Default: all
        tuned (full static output feedback); a diagonal mask gives a decentralized controller.
    bounds, initial, scale
        See :func:`~lmi_codesign.tunable.base.resolve_bounds`; parameter names are
        ``"k[i,j]"`` (row ``i`` = output, column ``j`` = input).
    fixed : array_like, shape (n_out, n_in), optional
        Values of the entries the mask holds fixed (default 0).
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    mask: np.ndarray | None = None
    bounds: object = None
    initial_values: Mapping[str, float] | None = None
    scale: object = None
    fixed: np.ndarray | None = None
    n_states: int = field(default=0, init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        object.__setattr__(self, "inputs", signal_tuple(self.name, "input", self.inputs))
        object.__setattr__(self, "outputs", signal_tuple(self.name, "output", self.outputs))
        shape = (len(self.outputs), len(self.inputs))
        mask = np.ones(shape, bool) if self.mask is None else np.asarray(self.mask, dtype=bool)
        if mask.shape != shape:
            raise StructureError(f"block {self.name!r}: mask must have shape {shape} "
                                 f"(outputs x inputs), found {mask.shape}")
        fixed = np.zeros(shape) if self.fixed is None else np.asarray(self.fixed, dtype=float)
        if fixed.shape != shape:
            raise StructureError(f"block {self.name!r}: fixed values must have shape {shape}, "
                                 f"found {fixed.shape}")
        mask.setflags(write=False)
        fixed = np.where(mask, 0.0, fixed)
        fixed.setflags(write=False)
        object.__setattr__(self, "mask", mask)
        object.__setattr__(self, "fixed", fixed)
        local = [f"k[{i},{j}]" for i, j in zip(*np.nonzero(mask))]
        object.__setattr__(self, "parameters", resolve_bounds(
            self.name, local, self.bounds, self.initial_values, self.scale))

    def _affine_data(self):
        M0 = self.fixed.copy()
        Ms = np.zeros((self.n_parameters,) + M0.shape)
        for k, (i, j) in enumerate(zip(*np.nonzero(self.mask))):
            Ms[k, i, j] = 1.0
        return M0, Ms


# ====================================================================== PID family
def _siso(name: str, inp, out) -> tuple[tuple[str, ...], tuple[str, ...]]:
    i = signal_tuple(name, "input", inp)
    o = signal_tuple(name, "output", out)
    if len(i) != 1 or len(o) != 1:
        raise StructureError(f"block {name!r}: a PI/PD/PID block reads one signal and drives "
                             f"one signal, found inputs {list(i)} and outputs {list(o)}")
    return i, o


def _check_tau(name: str, tau: float, tau_bounds: Sequence[float] | None
               ) -> tuple[float, tuple[float, float]]:
    tau = float(tau)
    if not (math.isfinite(tau) and tau > 0):
        raise StructureError(f"block {name!r}: the derivative filter time constant tau must be "
                             f"positive and finite, found {tau}")
    lo, hi = ((tau * _TAU_LOW, tau * _TAU_HIGH) if tau_bounds is None
              else map(float, tau_bounds))
    if not 0 < lo:
        raise StructureError(f"block {name!r}: tau bounds must be positive, found lower = {lo}")
    if lo > hi:
        raise StructureError(f"block {name!r}: inverted tau bounds: lower = {lo} > upper = "
                             f"{hi}")
    return tau, (lo, hi)


@dataclass(frozen=True, eq=False, repr=False)
class _PIDBase(TunableBlock):
    """Common implementation of PI, PD and PID (see the module docstring)."""

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    tau: float = 0.01
    tune_tau: bool = False
    tau_bounds: Sequence[float] | None = None
    bounds: object = None
    initial_values: Mapping[str, float] | None = None
    scale: object = None
    n_states: int = field(default=0, init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    _integral = True
    _derivative = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        i, o = _siso(self.name, self.inputs, self.outputs)
        object.__setattr__(self, "inputs", i)
        object.__setattr__(self, "outputs", o)
        local = ["kp"] + (["ki"] if self._integral else []) + (["kd"] if self._derivative
                                                              else [])
        defaults = {}
        if self._derivative:
            tau, (lo, hi) = _check_tau(self.name, self.tau, self.tau_bounds)
            object.__setattr__(self, "tau", tau)
            if self.tune_tau:
                local.append("tau")
                defaults["tau"] = (lo, hi, min(max(tau, lo), hi))
        elif self.tune_tau:
            raise StructureError(f"block {self.name!r}: a PI block has no derivative filter; "
                                 "tune_tau must be False")
        object.__setattr__(self, "n_states", int(self._integral) + int(self._derivative))
        specs = resolve_bounds(self.name, local, self.bounds, self.initial_values, self.scale,
                               defaults)
        if self.tune_tau and specs[-1].lower <= 0:
            raise StructureError(f"block {self.name!r}: tau must stay positive, found bounds "
                                 f"[{specs[-1].lower}, {specs[-1].upper}]")
        object.__setattr__(self, "parameters", specs)

    def _unpack(self, t: np.ndarray) -> tuple[float, float, float, float]:
        it = iter(t)
        kp = next(it)
        ki = next(it) if self._integral else 0.0
        kd = next(it) if self._derivative else 0.0
        tau = next(it) if self.tune_tau else self.tau
        return kp, ki, kd, tau

    def matrix(self, theta: Sequence[float]) -> np.ndarray:
        kp, ki, kd, tau = self._unpack(self._theta(theta))
        k = self.n_states
        M = np.zeros((k + 1, k + 1))
        s = 0
        if self._integral:           # x_i' = e, u += ki x_i
            M[s, k] = 1.0
            M[k, s] = ki
            s += 1
        if self._derivative:         # x_f' = (e - x_f)/tau, u += (kd/tau)(e - x_f)
            M[s, s] = -1.0 / tau
            M[s, k] = 1.0 / tau
            M[k, s] = -kd / tau
        M[k, k] = kp + (kd / tau if self._derivative else 0.0)
        return M

    def jacobian(self, theta: Sequence[float]) -> np.ndarray:
        t = self._theta(theta)
        kp, ki, kd, tau = self._unpack(t)
        k = self.n_states
        J = np.zeros((self.n_parameters, k + 1, k + 1))
        J[0, k, k] = 1.0                                  # d/dkp
        p = 1
        if self._integral:
            J[p, k, 0] = 1.0                              # d/dki
            p += 1
        if self._derivative:
            s = k - 1
            J[p, k, s] = -1.0 / tau                       # d/dkd
            J[p, k, k] = 1.0 / tau
            p += 1
            if self.tune_tau:                             # d/dtau
                J[p, s, s] = 1.0 / tau**2
                J[p, s, k] = -1.0 / tau**2
                J[p, k, s] = kd / tau**2
                J[p, k, k] = -kd / tau**2
        return J

    def affine(self):
        if self.tune_tau:
            return None
        # linear in (kp, ki, kd) at fixed tau: M = M(0) + sum_i theta_i dM/dtheta_i
        zero = np.zeros(self.n_parameters)
        return self.matrix(zero), self.jacobian(zero)


@dataclass(frozen=True, eq=False, repr=False)
class PI(_PIDBase):
    """Proportional-integral block ``u = (k_p + k_i/s) e`` (one state; affine in the gains).

    Parameters ``kp``, ``ki``.
    """

    _integral = True
    _derivative = False


@dataclass(frozen=True, eq=False, repr=False)
class PD(_PIDBase):
    """Proportional-derivative block with a filtered derivative
    ``u = (k_p + k_d s/(tau s + 1)) e`` (one state).

    Parameters ``kp``, ``kd`` and, with ``tune_tau=True``, ``tau`` (bounded in ``tau_bounds``,
    default ``[1e-3 tau, 1e3 tau]``, always positive). Affine in the gains when ``tau`` is fixed.
    """

    _integral = False
    _derivative = True


@dataclass(frozen=True, eq=False, repr=False)
class PID(_PIDBase):
    """PID block ``u = (k_p + k_i/s + k_d s/(tau s + 1)) e`` (two states).

    Parameters ``kp``, ``ki``, ``kd`` and, with ``tune_tau=True``, ``tau``. Affine in the gains
    when ``tau`` is fixed.
    """

    _integral = True
    _derivative = True


# ====================================================================== state space
@dataclass(frozen=True, eq=False, repr=False)
class StateSpaceBlock(AffineBlock):
    """A fixed-order state-space block with every entry of ``A, B, C, D`` tunable.

    Parameters
    ----------
    name : str
    inputs, outputs : sequence of str
    order : int
        Number of states ``k >= 0`` (``k = 0`` is a full static gain).
    strictly_proper : bool
        Hold ``D = 0`` (no direct feedthrough).
    bounds, initial_values, scale
        Parameter names ``"A[i,j]"``, ``"B[i,j]"``, ``"C[i,j]"``, ``"D[i,j]"``.
    initial : System, optional
        A starting realization (its matrices become the initial values).

    Notes
    -----
    The realization is over-parametrized (any state similarity gives the same transfer
    function), as in HIFOO (Burke et al. 2006); this does no harm to the local optimizer.
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    order: int = 1
    strictly_proper: bool = False
    bounds: object = None
    initial_values: Mapping[str, float] | None = None
    scale: object = None
    initial: System | None = None
    n_states: int = field(default=0, init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", _check_name(self.name))
        object.__setattr__(self, "inputs", signal_tuple(self.name, "input", self.inputs))
        object.__setattr__(self, "outputs", signal_tuple(self.name, "output", self.outputs))
        k = int(self.order)
        if k < 0 or k != self.order:
            raise StructureError(f"block {self.name!r}: expected a non-negative integer order, "
                                 f"found {self.order}")
        object.__setattr__(self, "n_states", k)
        ni, no = len(self.inputs), len(self.outputs)
        local = self._local_names(k, ni, no)
        init = dict(self.initial_values or {})
        if self.initial is not None:
            s = self.initial
            if (s.n_states, s.n_inputs, s.n_outputs) != (k, ni, no):
                raise StructureError(f"block {self.name!r}: initial realization has "
                                     f"{s.n_states} states, {s.n_inputs} inputs, {s.n_outputs} "
                                     f"outputs; expected {k}, {ni}, {no}")
            for lab, mat in (("A", s.A), ("B", s.B), ("C", s.C), ("D", s.D)):
                for i in range(mat.shape[0]):
                    for j in range(mat.shape[1]):
                        nm = f"{lab}[{i},{j}]"
                        if nm in local and nm not in init:
                            init[nm] = float(mat[i, j])
        object.__setattr__(self, "parameters", resolve_bounds(self.name, local, self.bounds,
                                                              init or None, self.scale))

    def _local_names(self, k: int, ni: int, no: int) -> list[str]:
        names = [f"A[{i},{j}]" for i in range(k) for j in range(k)]
        names += [f"B[{i},{j}]" for i in range(k) for j in range(ni)]
        names += [f"C[{i},{j}]" for i in range(no) for j in range(k)]
        if not self.strictly_proper:
            names += [f"D[{i},{j}]" for i in range(no) for j in range(ni)]
        return names

    def _affine_data(self):
        k = self.n_states
        M0 = np.zeros(self.shape)
        Ms = np.zeros((self.n_parameters,) + M0.shape)
        offsets = {"A": (0, 0), "B": (0, k), "C": (k, 0), "D": (k, k)}
        for p, spec in enumerate(self.parameters):
            local = spec.name[len(self.name) + 1:]
            lab, rest = local[0], local[2:-1]
            i, j = (int(v) for v in rest.split(","))
            r0, c0 = offsets[lab]
            Ms[p, r0 + i, c0 + j] = 1.0
        return M0, Ms


# ====================================================================== plant parameter
@dataclass(frozen=True, eq=False, repr=False)
class PlantParameterBlock(AffineBlock):
    """A normalized real plant parameter ``delta`` closing its LFR channel.

    The block is the static gain ``w_delta = delta * z_delta`` (``delta`` repeated on every
    channel pair of the parameter): its inputs are the parameter's ``z_delta`` outputs of the
    plant, its outputs the ``w_delta`` inputs. The physical value is
    ``nominal + scale * delta`` (:class:`~lmi_codesign.plants.PlantParameter`).

    Parameters
    ----------
    parameter : PlantParameter
        The plant parameter (its channels and physical scaling).
    name : str, optional
        Block name (default: the parameter's name).
    bounds : (lower, upper)
        Range of ``delta``, within ``[-1, 1]`` (default ``[-1, 1]``).
    initial : float
        Initial ``delta`` (default 0, the nominal value).
    """

    parameter: PlantParameter
    name: str = ""
    bounds: Sequence[float] = (-1.0, 1.0)
    initial: float = 0.0
    scale: float = 0.5
    inputs: tuple[str, ...] = field(default=(), init=False)
    outputs: tuple[str, ...] = field(default=(), init=False)
    n_states: int = field(default=0, init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.parameter, PlantParameter):
            raise StructureError(f"plant parameter block: expected a PlantParameter, found "
                                 f"{type(self.parameter).__name__}")
        object.__setattr__(self, "name", _check_name(self.name or self.parameter.name))
        object.__setattr__(self, "inputs", tuple(self.parameter.outputs))
        object.__setattr__(self, "outputs", tuple(self.parameter.inputs))
        try:
            lo, hi = (float(b) for b in self.bounds)
        except (TypeError, ValueError) as exc:
            raise StructureError(f"block {self.name!r}: bounds must be a pair (lower, upper), "
                                 f"found {self.bounds!r}") from exc
        if lo > hi:
            raise StructureError(f"block {self.name!r}: inverted bounds: lower = {lo} > "
                                 f"upper = {hi}")
        if lo < -1.0 or hi > 1.0:
            raise StructureError(f"block {self.name!r}: a normalized plant parameter must stay "
                                 f"in [-1, 1], found bounds [{lo}, {hi}]")
        object.__setattr__(self, "parameters", (ParameterSpec(f"{self.name}.delta", lo, hi,
                                                              float(self.initial),
                                                              float(self.scale)),))

    def _affine_data(self):
        k = len(self.inputs)
        return np.zeros((k, k)), np.eye(k)[None, :, :]

    def physical_value(self, delta: float) -> float:
        """Physical value of the parameter at the normalized ``delta``."""
        return self.parameter.to_value(delta)

