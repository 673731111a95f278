"""Continuous-time state-space systems with named signals and their interconnections (LFTs).

:class:`System` is a plain continuous-time state space ``x' = A x + B u, y = C x + D u`` whose
inputs, outputs and states have names (unique within each list). Plants with channel groups
and plant parameters are in :mod:`lmi_codesign.plants` (:class:`~lmi_codesign.plants.Plant`,
:class:`~lmi_codesign.plants.PlantParameter`), which builds on this module.

Interconnections keep the names: :func:`connect` closes any static or dynamic system around a
system by matching signal names, which is both the lower LFT (a controller from ``y`` to ``u``)
and the upper LFT (a parameter block from ``z_delta`` to ``w_delta``). :func:`series`,
:func:`feedback` and :func:`append` are built on it.

Conversion to and from :class:`control.StateSpace` keeps the signal names
(:meth:`System.to_control`, :meth:`System.from_control`).

Why not :func:`control.interconnect` (measured by ``benchmarks/bench_interconnect.py``,
python-control 0.10.2, results in ``benchmarks/results/interconnect.md``): where it closes a
loop it gives the same matrices (to 2e-16 relative, states in the same order), but it refuses
every loop with feedthrough on both sides, well posed or not ("algebraic loop detected"),
which includes the ELMO payload-mass LFT; it takes 7-36 times the CPU time of :func:`connect`
(20 times on the ELMO design plant with its PID; every channel and mass copy of a design
problem is one closure); it renames the states (``K_x1``) and needs the external names passed
again. Ours also uses the formula and state order of the exact closed loop that the certifier
re-derives (:func:`lmi_codesign.certify.exact.lower_lft`), and reports an ill-posed loop as a
:class:`~lmi_codesign.errors.DimensionError` with its condition number.
``tests/test_systems.py`` checks :func:`connect` and :func:`feedback` against python-control.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

from .errors import ChannelError, DimensionError
from .tolerances import WELL_POSED_COND

__all__ = [
    "System",
    "drop_unread_states",
    "connect",
    "series",
    "feedback",
    "append",
    "stacked_matrices",
    "static_gain",
    "default_names",
]

def default_names(prefix: str, count: int) -> tuple[str, ...]:
    """Return ``(prefix[0], ..., prefix[count-1])``, the names given to unnamed signals."""
    return tuple(f"{prefix}[{i}]" for i in range(count))


def _as_real_matrix(value: object, label: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DimensionError(f"{label}: expected a real numeric matrix, found "
                             f"{type(value).__name__}"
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
        """Static gain ``D - C A^{-1} B`` (raises ``numpy.linalg.LinAlgError`` if A is singular).

        One step of iterative refinement follows the solve: the flexible-structure models have
        ``cond(A) ~ 1e9`` and static gains that are sums of many cancelling modal terms, where
        the plain LU solution loses a few more digits than the conditioning explains (and how
        many depends on the BLAS kernels of the machine).
        """
        if self.n_states == 0:
            return np.array(self.D)
        X = np.linalg.solve(self.A, self.B)
        X = X + np.linalg.solve(self.A, self.B - self.A @ X)
        return self.D - self.C @ X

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
def stacked_matrices(systems: Sequence[System]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The systems' ``(A, B, C, D)`` stacked block-diagonally, in their order (no names)."""
    N = sum(s.n_states for s in systems)
    m = sum(s.n_inputs for s in systems)
    p = sum(s.n_outputs for s in systems)
    A = np.zeros((N, N))
    B = np.zeros((N, m))
    C = np.zeros((p, N))
    D = np.zeros((p, m))
    r = ci = co = 0
    for s in systems:
        ns, ms, ps = s.n_states, s.n_inputs, s.n_outputs
        A[r:r + ns, r:r + ns] = s.A
        B[r:r + ns, ci:ci + ms] = s.B
        C[co:co + ps, r:r + ns] = s.C
        D[co:co + ps, ci:ci + ms] = s.D
        r, ci, co = r + ns, ci + ms, co + ps
    return A, B, C, D


def append(*systems: System, name: str = "") -> System:
    """Block-diagonal stack of systems (inputs, outputs and states concatenated, names kept)."""
    ins: list[str] = []
    outs: list[str] = []
    sts: list[str] = []
    for k, s in enumerate(systems):
        ins += s.inputs
        outs += s.outputs
        prefix = f"{s.name}." if s.name else f"sys{k}."
        sts += [st if st.startswith(prefix) else prefix + st for st in s.states]
    return System(*stacked_matrices(systems), ins, outs, sts, name)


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
    nu = len(ui)
    M = np.eye(nu) - DK @ D22
    cond = np.linalg.cond(M) if nu else 1.0
    if not np.isfinite(cond) or cond > WELL_POSED_COND:
        raise DimensionError(f"connect: the loop between {sys._label()} and {block._label()} is "
                             f"not well posed: I - D_block D_loop is singular "
                             f"(condition {cond:.3g})")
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


def drop_unread_states(sys: System, among: Sequence[int]) -> System:
    """Remove the states among ``among`` that no other state and no output reads, exactly.

    A state ``i`` with ``A[j, i] = 0`` for every ``j != i`` and ``C[:, i] = 0`` (exact zeros of
    the float data) influences nothing: deleting its row and column leaves every other state's
    equation and every output unchanged, so the reduced system has the *same* transfer function
    and no rounding is involved. Removing one state can make another unread (a chain of
    integrators), so the test is repeated. Typical use: the integrator of a PI block whose
    integral gain is exactly 0 -- it integrates its input, is read by nothing, and is not part
    of a minimal realization of that controller (whose implementation then has no such state).
    Only the listed states are candidates (e.g. controller states: an unread *plant* mode with
    a non-negative eigenvalue would make the real interconnection unstable).
    """
    keep = list(range(sys.n_states))
    cand = set(int(i) for i in among)
    changed = True
    while changed:
        changed = False
        for i in list(keep):
            if i not in cand:
                continue
            others = [j for j in keep if j != i]
            if not np.any(sys.A[others, i]) and not np.any(sys.C[:, i]):
                keep.remove(i)
                changed = True
    if len(keep) == sys.n_states:
        return sys
    return System(sys.A[np.ix_(keep, keep)], sys.B[keep, :], sys.C[:, keep], sys.D, sys.inputs,
                  sys.outputs, [sys.states[i] for i in keep], sys.name)
