"""Continuous-time state-space systems with named signals, plants with channel groups, LFTs.

Two types carry all the plant and controller data in the package:

* :class:`System` -- a plain continuous-time state space ``x' = A x + B u, y = C x + D u`` whose
  inputs, outputs and states have names (unique within each list);
* :class:`Plant` -- a :class:`System` plus the partition of its inputs into disturbances ``w``,
  controls ``u`` and parameter channels ``w_delta``, and of its outputs into performances ``z``,
  measurements ``y`` and parameter channels ``z_delta`` (the partition idea follows
  RobustAndOptimalControl.jl's ``ExtendedStateSpace``). Plant parameters such as the payload mass
  are :class:`PlantParameter` objects: ``value = nominal + scale * delta`` with
  ``delta in [-1, 1]`` closed as ``w_delta = delta * z_delta`` on their channels (an upper LFT).

Interconnections keep the names: :func:`connect` closes any static or dynamic system around a
system by matching signal names, which is both the lower LFT (a controller from ``y`` to ``u``)
and the upper LFT (a parameter block from ``z_delta`` to ``w_delta``). :func:`series`,
:func:`feedback` and :func:`append` are built on it.

Conversion to and from :class:`control.StateSpace` keeps the signal names
(:meth:`System.to_control`, :meth:`System.from_control`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np

from .errors import ChannelError, DimensionError

__all__ = [
    "System",
    "Plant",
    "PlantParameter",
    "GROUPS_IN",
    "GROUPS_OUT",
    "connect",
    "series",
    "feedback",
    "append",
    "static_gain",
    "default_names",
]

#: Input channel groups of a plant, in the order of the standard form.
GROUPS_IN = ("w", "u", "w_delta")
#: Output channel groups of a plant, in the order of the standard form.
GROUPS_OUT = ("z", "y", "z_delta")


def default_names(prefix: str, count: int) -> tuple[str, ...]:
    """Return ``(prefix[0], ..., prefix[count-1])``, the names given to unnamed signals."""
    return tuple(f"{prefix}[{i}]" for i in range(count))


def _as_real_matrix(value: object, label: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DimensionError(f"{label}: expected a real numeric matrix, found {type(value).__name__}"
                             f" ({exc})") from exc
    if np.iscomplexobj(np.asarray(value)):
        raise DimensionError(f"{label}: expected real data, found complex entries")
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        # a vector fills whichever dimension is free; default is a column
        if shape[1] == 1 or (shape[0] is not None and shape[0] != 1 and arr.size == shape[0]):
            arr = arr.reshape(-1, 1)
        elif shape[0] == 1 or (shape[1] is not None and arr.size == shape[1]):
            arr = arr.reshape(1, -1)
        else:
            arr = arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise DimensionError(f"{label}: expected a 2-D matrix, found an array with {arr.ndim} "
                             f"dimensions")
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            what = "rows" if axis == 0 else "columns"
            raise DimensionError(f"{label}: expected {want} {what}, found {arr.shape[axis]} "
                                 f"(shape {arr.shape})")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise DimensionError(f"{label}: expected finite entries, found {arr[tuple(bad)]} at "
                             f"row {bad[0]}, column {bad[1]}")
    arr.setflags(write=False)
    return arr


def _check_names(names: Sequence[str] | None, count: int, prefix: str, label: str
                 ) -> tuple[str, ...]:
    if names is None:
        return default_names(prefix, count)
    names = tuple(str(n) for n in names)
    if len(names) != count:
        raise ChannelError(f"{label}: expected {count} names, found {len(names)} ({list(names)})")
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ChannelError(f"{label}: name {n!r} appears more than once")
        seen.add(n)
    return names


@dataclass(frozen=True, eq=False)
class System:
    """A continuous-time linear system with named signals.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices (n x n, n x m, p x n, p x m). Empty dimensions are allowed
        (a static gain has n = 0). Entries must be finite reals.
    inputs, outputs, states : sequence of str, optional
        Unique signal names; default ``u[i]``, ``y[i]``, ``x[i]``.
    name : str
        A label used in messages.

    Notes
    -----
    Only continuous time is supported; :meth:`from_control` rejects discrete-time systems.
    Instances are immutable (the arrays are read-only).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    name: str = ""

    def __init__(self, A, B, C, D, inputs: Sequence[str] | None = None,
                 outputs: Sequence[str] | None = None, states: Sequence[str] | None = None,
                 name: str = "") -> None:
        label = f"system {name!r}" if name else "system"
        A_ = np.asarray(A, dtype=float) if np.size(A) else np.zeros((0, 0))
        if A_.ndim == 2 and A_.shape[0] != A_.shape[1]:
            raise DimensionError(f"{label}: A must be square, found shape {A_.shape}")
        A_ = _as_real_matrix(A_, f"{label}: A", (None, None))
        n = A_.shape[0]
        D_ = _as_real_matrix(D, f"{label}: D", (None, None)) if np.size(D) else None
        B_arr = np.asarray(B, dtype=float)
        C_arr = np.asarray(C, dtype=float)
        m = (D_.shape[1] if D_ is not None else
             (B_arr.reshape(n, -1).shape[1] if n and B_arr.size else 0))
        p = (D_.shape[0] if D_ is not None else
             (C_arr.reshape(-1, n).shape[0] if n and C_arr.size else 0))
        if D_ is None:
            if n == 0:
                m = len(inputs) if inputs is not None else 0
                p = len(outputs) if outputs is not None else 0
            D_ = np.zeros((p, m))
            D_.setflags(write=False)
        B_ = (_as_real_matrix(B_arr, f"{label}: B", (n, m)) if B_arr.size or n * m
              else _frozen_zeros(n, m))
        C_ = (_as_real_matrix(C_arr, f"{label}: C", (p, n)) if C_arr.size or n * p
              else _frozen_zeros(p, n))
        object.__setattr__(self, "A", A_)
        object.__setattr__(self, "B", B_)
        object.__setattr__(self, "C", C_)
        object.__setattr__(self, "D", D_)
        object.__setattr__(self, "inputs", _check_names(inputs, m, "u", f"{label}: inputs"))
        object.__setattr__(self, "outputs", _check_names(outputs, p, "y", f"{label}: outputs"))
        object.__setattr__(self, "states", _check_names(states, n, "x", f"{label}: states"))
        object.__setattr__(self, "name", str(name))

    # ------------------------------------------------------------------ basic properties
    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B.shape[1] if self.n_states else self.D.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs p."""
        return self.C.shape[0] if self.n_states else self.D.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of A."""
        return np.linalg.eigvals(self.A) if self.n_states else np.zeros(0, dtype=complex)

    def spectral_abscissa(self) -> float:
        """Largest real part of the poles (``-inf`` for a static system)."""
        return float(np.max(self.poles().real)) if self.n_states else -np.inf

    def is_stable(self) -> bool:
        """Floating-point test that every pole has a negative real part (not a proof)."""
        return self.spectral_abscissa() < 0.0

    def __repr__(self) -> str:
        return (f"System({self.name!r}, states={self.n_states}, inputs={list(self.inputs)}, "
                f"outputs={list(self.outputs)})")

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, s: complex) -> np.ndarray:
        """Transfer matrix ``C (s I - A)^{-1} B + D`` at the complex point ``s``."""
        if self.n_states == 0:
            return self.D.astype(complex)
        lhs = s * np.eye(self.n_states) - self.A
        return self.C @ np.linalg.solve(lhs, self.B.astype(complex)) + self.D

    def freqresp(self, omega: Iterable[float]) -> np.ndarray:
        """Frequency response at ``s = j omega`` for each omega; shape ``(len(omega), p, m)``."""
        omega = np.atleast_1d(np.asarray(list(omega) if not isinstance(omega, np.ndarray)
                                         else omega, dtype=float))
        if self.n_states == 0:
            return np.broadcast_to(self.D.astype(complex), (omega.size,) + self.D.shape).copy()
        # Hessenberg-free but vectorised: one complex solve per frequency.
        out = np.empty((omega.size, self.n_outputs, self.n_inputs), dtype=complex)
        eye = np.eye(self.n_states)
        Bc = self.B.astype(complex)
        for k, w in enumerate(omega):
            out[k] = self.C @ np.linalg.solve(1j * w * eye - self.A, Bc) + self.D
        return out

    def dcgain(self) -> np.ndarray:
        """Static gain ``D - C A^{-1} B`` (raises ``numpy.linalg.LinAlgError`` if A is singular)."""
        if self.n_states == 0:
            return np.array(self.D)
        return self.D - self.C @ np.linalg.solve(self.A, self.B)

    # ------------------------------------------------------------------ selection
    def input_index(self, names: Iterable[str]) -> list[int]:
        """Indices of the named inputs (raises :class:`ChannelError` naming a missing one)."""
        return _indices(self.inputs, names, f"{self._label()} inputs")

    def output_index(self, names: Iterable[str]) -> list[int]:
        """Indices of the named outputs (raises :class:`ChannelError` naming a missing one)."""
        return _indices(self.outputs, names, f"{self._label()} outputs")

    def subsystem(self, inputs: Sequence[str] | None = None,
                  outputs: Sequence[str] | None = None, name: str | None = None) -> "System":
        """The system restricted to some inputs and outputs (by name, in the given order)."""
        ii = self.input_index(inputs) if inputs is not None else list(range(self.n_inputs))
        oo = self.output_index(outputs) if outputs is not None else list(range(self.n_outputs))
        return System(self.A, self.B[:, ii], self.C[oo, :], self.D[np.ix_(oo, ii)],
                      [self.inputs[i] for i in ii], [self.outputs[i] for i in oo], self.states,
                      self.name if name is None else name)

    def rename(self, inputs: Mapping[str, str] | None = None,
               outputs: Mapping[str, str] | None = None, name: str | None = None,
               state_prefix: str | None = None) -> "System":
        """A copy with some signals renamed (``{old: new}``) and optionally states prefixed."""
        ins = [(inputs or {}).get(n, n) for n in self.inputs]
        outs = [(outputs or {}).get(n, n) for n in self.outputs]
        states = ([f"{state_prefix}{s}" for s in self.states] if state_prefix is not None
                  else self.states)
        return System(self.A, self.B, self.C, self.D, ins, outs, states,
                      self.name if name is None else name)

    def similarity(self, T: np.ndarray, Tinv: np.ndarray | None = None) -> "System":
        """The system in state coordinates ``x = T x_new``."""
        T = np.asarray(T, dtype=float)
        Tinv = np.linalg.inv(T) if Tinv is None else Tinv
        return System(Tinv @ self.A @ T, Tinv @ self.B, self.C @ T, self.D, self.inputs,
                      self.outputs, self.states, self.name)

    def _label(self) -> str:
        return f"system {self.name!r}" if self.name else "system"

    # ------------------------------------------------------------------ python-control
    def to_control(self):
        """Return a :class:`control.StateSpace` with the same data and signal names."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, inputs=list(self.inputs),
                          outputs=list(self.outputs), states=list(self.states) or None,
                          name=self.name or None)

    @classmethod
    def from_control(cls, sys, name: str | None = None) -> "System":
        """Build from a :class:`control.StateSpace` or ``TransferFunction`` (continuous time).

        Signal names are kept. A discrete-time system raises :class:`DimensionError`.
        """
        import control

        given = getattr(sys, "name", "")
        if isinstance(sys, control.TransferFunction):
            sys = control.ss(sys)   # python-control names it "<name>$converted"
        if not isinstance(sys, control.StateSpace):
            raise DimensionError(f"expected a control.StateSpace or TransferFunction, found "
                                 f"{type(sys).__name__}")
        dt = getattr(sys, "dt", 0)
        if dt not in (0, None) and dt is not False:
            raise DimensionError(f"expected a continuous-time system (dt = 0), found dt = {dt}: "
                                 "lmi_codesign handles continuous time only")
        ins = list(sys.input_labels)
        outs = list(sys.output_labels)
        states = list(sys.state_labels)
        nm = name if name is not None else (given if not str(given).startswith("sys[")
                                            else "")
        return cls(sys.A, sys.B, sys.C, sys.D, ins, outs, states, nm)


def _frozen_zeros(r: int, c: int) -> np.ndarray:
    z = np.zeros((r, c))
    z.setflags(write=False)
    return z


def _indices(names: Sequence[str], wanted: Iterable[str], label: str) -> list[int]:
    pos = {n: i for i, n in enumerate(names)}
    out = []
    for w in wanted:
        if w not in pos:
            raise ChannelError(f"{label}: no signal named {w!r}; available: {list(names)}")
        out.append(pos[w])
    return out


def static_gain(K, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None,
                name: str = "") -> System:
    """A static gain ``y = K u`` as a :class:`System` with no states."""
    K = _as_real_matrix(K, f"gain {name!r}", (None, None))
    return System(np.zeros((0, 0)), np.zeros((0, K.shape[1])), np.zeros((K.shape[0], 0)), K,
                  inputs, outputs, (), name)


# ====================================================================== interconnection
def append(*systems: System, name: str = "") -> System:
    """Block-diagonal stack of systems (inputs, outputs and states concatenated, names kept)."""
    As, Bs, Cs, Ds = [], [], [], []
    ins: list[str] = []
    outs: list[str] = []
    sts: list[str] = []
    for k, s in enumerate(systems):
        As.append(s.A)
        Bs.append(s.B)
        Cs.append(s.C)
        Ds.append(s.D)
        ins += s.inputs
        outs += s.outputs
        prefix = f"{s.name}." if s.name else f"sys{k}."
        sts += [st if st.startswith(prefix) else prefix + st for st in s.states]
    def bd(blocks, rows, cols):
        if not blocks:
            return np.zeros((0, 0))
        full = np.zeros((sum(rows), sum(cols)))
        r = c = 0
        for b, nr, nc in zip(blocks, rows, cols):
            full[r:r + nr, c:c + nc] = b
            r += nr
            c += nc
        return full

    n = [s.n_states for s in systems]
    m = [s.n_inputs for s in systems]
    p = [s.n_outputs for s in systems]
    return System(bd(As, n, n), bd(Bs, n, m), bd(Cs, p, n), bd(Ds, p, m), ins, outs, sts, name)


def connect(sys: System, block: System, *, keep_outputs: Sequence[str] | None = None,
            name: str | None = None) -> System:
    """Close ``block`` around ``sys`` by signal names.

    Every input of ``block`` must be an output of ``sys`` and every output of ``block`` an input
    of ``sys``; the loop ``sys_in[block.outputs] = block(sys_out[block.inputs])`` is closed.
    The result has the remaining inputs of ``sys`` and its remaining outputs (or the outputs
    listed in ``keep_outputs``, which may include the loop signals), and the states of ``sys``
    followed by those of ``block``.

    With ``block`` a controller from ``y`` to ``u`` this is the lower LFT
    :math:`\\mathcal F_l(P, K)`; with ``block = delta I`` from ``z_delta`` to ``w_delta`` it is the
    upper LFT :math:`\\mathcal F_u(P, \\Delta)`.

    Raises
    ------
    ChannelError
        If a block signal has no partner in ``sys``.
    DimensionError
        If the loop is not well posed (``I - D_block D_loop`` singular).
    """
    yi = _indices(sys.outputs, block.inputs, f"connect: outputs of {sys._label()} "
                  f"(needed by inputs of {block._label()})")
    ui = _indices(sys.inputs, block.outputs, f"connect: inputs of {sys._label()} "
                  f"(driven by outputs of {block._label()})")
    w_idx = [i for i in range(sys.n_inputs) if i not in set(ui)]
    if keep_outputs is None:
        z_idx = [i for i in range(sys.n_outputs) if i not in set(yi)]
    else:
        z_idx = sys.output_index(keep_outputs)
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    B1, B2 = B[:, w_idx], B[:, ui]
    C2 = C[yi, :]
    D21, D22 = D[np.ix_(yi, w_idx)], D[np.ix_(yi, ui)]
    AK, BK, CK, DK = block.A, block.B, block.C, block.D
    n, nk = sys.n_states, block.n_states
    nu = len(ui)
    M = np.eye(nu) - DK @ D22
    cond = np.linalg.cond(M) if nu else 1.0
    if not np.isfinite(cond) or cond > 1e12:
        raise DimensionError(f"connect: the loop between {sys._label()} and {block._label()} is "
                             f"not well posed: I - D_block D_loop is singular (condition {cond:.3g})")
    Minv = np.linalg.inv(M) if nu else np.zeros((0, 0))
    # u = Minv (DK C2 x + CK xK + DK D21 w)
    Ux = Minv @ DK @ C2
    Uk = Minv @ CK
    Uw = Minv @ DK @ D21
    # y = C2 x + D21 w + D22 u
    Yx = C2 + D22 @ Ux
    Yk = D22 @ Uk
    Yw = D21 + D22 @ Uw
    Acl = np.block([[A + B2 @ Ux, B2 @ Uk], [BK @ Yx, AK + BK @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uw, BK @ Yw])
    Cz, Dz = C[z_idx, :], D[np.ix_(z_idx, w_idx)]
    Dzu = D[np.ix_(z_idx, ui)]
    Ccl = np.hstack([Cz + Dzu @ Ux, Dzu @ Uk])
    Dcl = Dz + Dzu @ Uw
    prefix = f"{block.name}." if block.name else "K."
    states = list(sys.states) + [s if s.startswith(prefix) else prefix + s for s in block.states]
    states = _dedupe(states)
    return System(Acl, Bcl, Ccl, Dcl, [sys.inputs[i] for i in w_idx],
                  [sys.outputs[i] for i in z_idx], states,
                  sys.name if name is None else name)


def _dedupe(names: list[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for n in names:
        if n in seen:
            seen[n] += 1
            out.append(f"{n}#{seen[n]}")
        else:
            seen[n] = 0
            out.append(n)
    return out


def series(first: System, second: System, name: str = "") -> System:
    """``second`` after ``first``: every input of ``second`` must be an output of ``first``.

    The result maps the inputs of ``first`` to the outputs of ``second``.
    """
    oi = _indices(first.outputs, second.inputs, f"series: outputs of {first._label()}")
    n1, n2 = first.n_states, second.n_states
    C1, D1 = first.C[oi, :], first.D[oi, :]
    A = np.block([[first.A, np.zeros((n1, n2))], [second.B @ C1, second.A]])
    B = np.vstack([first.B, second.B @ D1])
    C = np.hstack([second.D @ C1, second.C])
    D = second.D @ D1
    states = _dedupe([f"{first.name or 'G1'}.{s}" for s in first.states]
                     + [f"{second.name or 'G2'}.{s}" for s in second.states])
    return System(A, B, C, D, first.inputs, second.outputs, states, name)


def feedback(sys: System, block: System, sign: float = -1.0, name: str = "") -> System:
    """Feedback loop ``u = r + sign * block(y)``: inputs are renamed references ``r``.

    ``block`` maps outputs of ``sys`` to inputs of ``sys`` (by name); the result keeps all inputs
    (now the exogenous references added at the same points) and all outputs of ``sys``.
    """
    signed = System(block.A, block.B, sign * block.C, sign * block.D, block.inputs,
                    block.outputs, block.states, block.name or "K")
    # Duplicate the loop inputs so that they stay available as references.
    ui = sys.input_index(signed.outputs)
    extra_in = [f"{sys.inputs[i]}__loop" for i in ui]
    B = np.hstack([sys.B, sys.B[:, ui]])
    D = np.hstack([sys.D, sys.D[:, ui]])
    widened = System(sys.A, B, sys.C, D, list(sys.inputs) + extra_in, sys.outputs, sys.states,
                     sys.name)
    renamed = signed.rename(outputs={n: f"{n}__loop" for n in signed.outputs})
    return connect(widened, renamed, keep_outputs=list(sys.outputs), name=name or sys.name)


# ====================================================================== plants
@dataclass(frozen=True)
class PlantParameter:
    """A real plant parameter in LFR form: ``value = nominal + scale * delta``, ``|delta| <= 1``.

    Closing the parameter means ``w_delta = delta * z_delta`` on the listed channels (``delta``
    repeated once per channel pair).

    Parameters
    ----------
    name : str
        Parameter name (for example ``"payload_mass"``).
    nominal, scale : float
        Physical value at ``delta = 0`` and half-range (``scale > 0``).
    inputs, outputs : tuple of str
        The plant's ``w_delta`` inputs and ``z_delta`` outputs for this parameter (same count).
    unit : str
        Physical unit, for reports.
    """

    name: str
    nominal: float
    scale: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    unit: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.nominal) and np.isfinite(self.scale) and self.scale > 0):
            raise ChannelError(f"parameter {self.name!r}: expected a finite nominal and a "
                               f"positive scale, found nominal={self.nominal}, scale={self.scale}")
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        if len(self.inputs) != len(self.outputs) or not self.inputs:
            raise ChannelError(f"parameter {self.name!r}: expected as many w_delta inputs as "
                               f"z_delta outputs (at least one), found {len(self.inputs)} and "
                               f"{len(self.outputs)}")

    @property
    def low(self) -> float:
        """Physical value at ``delta = -1``."""
        return self.nominal - self.scale

    @property
    def high(self) -> float:
        """Physical value at ``delta = +1``."""
        return self.nominal + self.scale

    def to_delta(self, value: float) -> float:
        """Normalized ``delta`` of a physical value (raises if outside ``[low, high]``)."""
        d = (float(value) - self.nominal) / self.scale
        if not -1.0 - 1e-12 <= d <= 1.0 + 1e-12:
            raise ChannelError(f"parameter {self.name!r}: value {value} {self.unit} is outside "
                               f"its declared range [{self.low}, {self.high}] {self.unit}")
        return float(np.clip(d, -1.0, 1.0))

    def to_value(self, delta: float) -> float:
        """Physical value of a normalized ``delta``."""
        return self.nominal + self.scale * float(delta)

    def block(self, delta: float) -> System:
        """The static block ``w_delta = delta * z_delta`` for these channels."""
        k = len(self.inputs)
        return static_gain(delta * np.eye(k), self.outputs, self.inputs, f"delta_{self.name}")


@dataclass(frozen=True, eq=False)
class Plant:
    """A plant in standard (LFR) form: a :class:`System` with its channels grouped.

    Inputs are partitioned into ``w`` (disturbances), ``u`` (controls) and ``w_delta`` (parameter
    channels); outputs into ``z`` (performance), ``y`` (measurements) and ``z_delta``. Every
    signal belongs to exactly one group. ``parameters`` describe how the ``delta`` channels close.

    The standard-form blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22`` of the HIFOO plant
    structure are available as properties (parameter channels excluded).
    """

    system: System
    w: tuple[str, ...]
    u: tuple[str, ...]
    z: tuple[str, ...]
    y: tuple[str, ...]
    w_delta: tuple[str, ...] = ()
    z_delta: tuple[str, ...] = ()
    parameters: tuple[PlantParameter, ...] = ()
    metadata: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for g in ("w", "u", "z", "y", "w_delta", "z_delta"):
            object.__setattr__(self, g, tuple(getattr(self, g)))
        object.__setattr__(self, "parameters", tuple(self.parameters))
        s = self.system
        for kind, groups, names in (("input", GROUPS_IN, s.inputs),
                                    ("output", GROUPS_OUT, s.outputs)):
            listed: dict[str, str] = {}
            for g in groups:
                for n in getattr(self, g):
                    if n in listed:
                        raise ChannelError(f"plant {s.name!r}: {kind} {n!r} is listed in both "
                                           f"groups {listed[n]!r} and {g!r}")
                    if n not in names:
                        raise ChannelError(f"plant {s.name!r}: group {g!r} lists {kind} {n!r}, "
                                           f"which the system does not have; available: "
                                           f"{list(names)}")
                    listed[n] = g
            missing = [n for n in names if n not in listed]
            if missing:
                raise ChannelError(f"plant {s.name!r}: {kind}s {missing} belong to no channel "
                                   f"group; every {kind} must be in one of {list(groups)}")
        if not self.w:
            raise ChannelError(f"plant {s.name!r}: expected at least one disturbance input (w), "
                               "found none")
        if not self.z:
            raise ChannelError(f"plant {s.name!r}: expected at least one performance output (z), "
                               "found none")
        pin = [n for p in self.parameters for n in p.inputs]
        pout = [n for p in self.parameters for n in p.outputs]
        if sorted(pin) != sorted(self.w_delta) or sorted(pout) != sorted(self.z_delta):
            raise ChannelError(f"plant {s.name!r}: parameter channels {pin} -> {pout} do not match "
                               f"the groups w_delta={list(self.w_delta)}, "
                               f"z_delta={list(self.z_delta)}")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_matrices(cls, A, B1, B2, C1, C2, D11=None, D12=None, D21=None, D22=None, *,
                      w: Sequence[str] | None = None, u: Sequence[str] | None = None,
                      z: Sequence[str] | None = None, y: Sequence[str] | None = None,
                      states: Sequence[str] | None = None, name: str = "",
                      metadata: Mapping[str, object] | None = None) -> "Plant":
        """Build a plant from the standard-form blocks (missing D blocks are zero).

        Shapes are checked block by block; the error names the block (``B1``, ``D21``, ...).
        """
        label = f"plant {name!r}" if name else "plant"
        A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise DimensionError(f"{label}: A must be a square matrix, found shape {A.shape}")
        n = A.shape[0]
        B1 = _as_real_matrix(B1, f"{label}: B1", (n, None))
        B2 = _as_real_matrix(B2, f"{label}: B2", (n, None))
        C1 = _as_real_matrix(C1, f"{label}: C1", (None, n))
        C2 = _as_real_matrix(C2, f"{label}: C2", (None, n))
        nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]

        def blk(val, lab, r, c):
            if val is None or (np.size(val) == 0 and r * c == 0):
                return np.zeros((r, c))
            return _as_real_matrix(val, f"{label}: {lab}", (r, c))

        D11 = blk(D11, "D11", nz, nw)
        D12 = blk(D12, "D12", nz, nu)
        D21 = blk(D21, "D21", ny, nw)
        D22 = blk(D22, "D22", ny, nu)
        w = _check_names(w, nw, "w", f"{label}: w")
        u = _check_names(u, nu, "u", f"{label}: u")
        z = _check_names(z, nz, "z", f"{label}: z")
        y = _check_names(y, ny, "y", f"{label}: y")
        system = System(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                        np.block([[D11, D12], [D21, D22]]), w + u, z + y, states, name)
        return cls(system, w, u, z, y, metadata=dict(metadata or {}))

    # ------------------------------------------------------------------ blocks
    @property
    def name(self) -> str:
        return self.system.name

    @property
    def n_states(self) -> int:
        return self.system.n_states

    def block(self, outputs: str | Sequence[str], inputs: str | Sequence[str]) -> np.ndarray:
        """The D-matrix block between output group(s) and input group(s)."""
        oo = self.system.output_index(self._group_names(outputs))
        ii = self.system.input_index(self._group_names(inputs))
        return self.system.D[np.ix_(oo, ii)]

    def _group_names(self, groups: str | Sequence[str]) -> list[str]:
        groups = [groups] if isinstance(groups, str) else list(groups)
        names: list[str] = []
        for g in groups:
            if g not in GROUPS_IN + GROUPS_OUT:
                raise ChannelError(f"unknown channel group {g!r}; expected one of "
                                   f"{list(GROUPS_IN + GROUPS_OUT)}")
            names += getattr(self, g)
        return names

    def _B(self, group: str) -> np.ndarray:
        return self.system.B[:, self.system.input_index(getattr(self, group))]

    def _C(self, group: str) -> np.ndarray:
        return self.system.C[self.system.output_index(getattr(self, group)), :]

    A = property(lambda self: self.system.A, doc="State matrix A.")
    B1 = property(lambda self: self._B("w"), doc="Disturbance input matrix B1.")
    B2 = property(lambda self: self._B("u"), doc="Control input matrix B2.")
    C1 = property(lambda self: self._C("z"), doc="Performance output matrix C1.")
    C2 = property(lambda self: self._C("y"), doc="Measurement output matrix C2.")
    D11 = property(lambda self: self.block("z", "w"), doc="Feedthrough w -> z.")
    D12 = property(lambda self: self.block("z", "u"), doc="Feedthrough u -> z.")
    D21 = property(lambda self: self.block("y", "w"), doc="Feedthrough w -> y.")
    D22 = property(lambda self: self.block("y", "u"), doc="Feedthrough u -> y.")

    def parameter(self, name: str) -> PlantParameter:
        """The plant parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise ChannelError(f"plant {self.name!r}: no parameter named {name!r}; available: "
                           f"{[p.name for p in self.parameters]}")

    def __repr__(self) -> str:
        return (f"Plant({self.name!r}, states={self.n_states}, w={len(self.w)}, u={len(self.u)}, "
                f"z={len(self.z)}, y={len(self.y)}, parameters={[p.name for p in self.parameters]})")

    # ------------------------------------------------------------------ transformations
    def with_parameters(self, values: Mapping[str, float] | None = None, *,
                        normalized: bool = False) -> "Plant":
        """Close parameter channels (upper LFT). Parameters not listed close at nominal.

        Parameters
        ----------
        values : mapping name -> value
            Physical values (or normalized deltas if ``normalized``).
        """
        values = dict(values or {})
        unknown = set(values) - {p.name for p in self.parameters}
        if unknown:
            raise ChannelError(f"plant {self.name!r}: unknown parameters {sorted(unknown)}; "
                               f"available: {[p.name for p in self.parameters]}")
        sys = self.system
        for p in self.parameters:
            v = values.get(p.name)
            delta = 0.0 if v is None else (float(v) if normalized else p.to_delta(v))
            if normalized and not -1.0 <= delta <= 1.0:
                raise ChannelError(f"parameter {p.name!r}: normalized value {delta} is outside "
                                   "[-1, 1]")
            sys = connect(sys, p.block(delta))
        meta = dict(self.metadata)
        meta["closed_parameters"] = {p.name: (values.get(p.name, p.nominal) if not normalized
                                              else p.to_value(values.get(p.name, 0.0)))
                                     for p in self.parameters}
        return Plant(sys, self.w, self.u, self.z, self.y, metadata=meta)

    def select(self, w: Sequence[str] | None = None, z: Sequence[str] | None = None) -> "Plant":
        """Keep only some disturbances and performance outputs (by name)."""
        w = self.w if w is None else tuple(w)
        z = self.z if z is None else tuple(z)
        ins = list(w) + list(self.u) + list(self.w_delta)
        outs = list(z) + list(self.y) + list(self.z_delta)
        return Plant(self.system.subsystem(ins, outs), w, self.u, z, self.y, self.w_delta,
                     self.z_delta, self.parameters, self.metadata)

    def closed_loop(self, controller: System, *, keep_parameters: bool = False) -> System:
        """Lower LFT with ``controller`` (inputs among ``y``, outputs among ``u``, by name).

        Controls the controller does not drive are left at zero and measurements it does not
        read are ignored. Returns the system from ``w`` to ``z`` (plus ``w_delta -> z_delta`` if
        ``keep_parameters``; otherwise those channels are dropped, i.e. ``delta = 0``).
        """
        extra_u = [n for n in controller.outputs if n not in self.u]
        extra_y = [n for n in controller.inputs if n not in self.y]
        if extra_u or extra_y:
            raise ChannelError(
                f"plant {self.name!r}: controller {controller.name!r} uses signals that are not "
                f"plant controls/measurements: outputs {extra_u} (expected among u = "
                f"{list(self.u)}), inputs {extra_y} (expected among y = {list(self.y)})")
        cl = connect(self.system, controller)
        ins = list(self.w) + (list(self.w_delta) if keep_parameters else [])
        outs = list(self.z) + (list(self.z_delta) if keep_parameters else [])
        return cl.subsystem(ins, outs, name=f"{self.name}*{controller.name}".strip("*"))

    def to_control(self):
        """The plant's :class:`System` as a :class:`control.StateSpace` (names kept)."""
        return self.system.to_control()

    @classmethod
    def from_control(cls, sys, *, w: Sequence[str], u: Sequence[str], z: Sequence[str],
                     y: Sequence[str], name: str | None = None) -> "Plant":
        """Build from a :class:`control.StateSpace` by naming the signals of each group."""
        system = System.from_control(sys, name=name)
        return cls(system, tuple(w), tuple(u), tuple(z), tuple(y))
