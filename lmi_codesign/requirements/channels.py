"""Channels and weights: a requirement's closed-loop channel plant on the design plant."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ChannelError, StructureError
from ..plants import Plant
from ..systems import System, append

__all__ = ["Channel", "as_weight", "highpass_weight", "channel_plant", "points"]


@dataclass(frozen=True, eq=False)
class Channel:
    """One weighted, normalized closed-loop channel.

    Attributes
    ----------
    name : str
        Unique channel name (``"<requirement>"`` or ``"<requirement>[i]"``).
    requirement : str
        Name of the requirement that produced it.
    plant : Plant
        ``w_j -> z_j`` weighted and normalized; ``u``/``y`` the structure's signals.
    """

    name: str
    requirement: str
    plant: Plant


# ====================================================================== weights
def as_weight(weight: Any, size: int, label: str) -> System | None:
    """A weight as a square ``size x size`` :class:`System` (None for the identity).

    Accepts None, a scalar, a vector (diagonal gains), a matrix, a SISO system (repeated on the
    diagonal), a square MIMO system, or a python-control LTI object.

    Raises
    ------
    StructureError
        If the weight has the wrong size or an unstable pole (an unstable weight in series with
        the loop cannot be stabilized by any controller).
    """
    if weight is None:
        return None
    if not isinstance(weight, System):
        try:
            import control

            if isinstance(weight, (control.StateSpace, control.TransferFunction)):
                weight = System.from_control(weight)
        except ImportError:  # pragma: no cover - control is a dependency
            pass
    if isinstance(weight, System):
        if weight.n_inputs == 1 and weight.n_outputs == 1 and size != 1:
            weight = append(*[weight.rename({n: f"{i}.{n}" for n in weight.inputs},
                                            {n: f"{i}.{n}" for n in weight.outputs},
                                            state_prefix=f"{i}.") for i in range(size)])
        if (weight.n_inputs, weight.n_outputs) != (size, size):
            raise StructureError(f"{label}: expected a SISO or {size} x {size} weight, found "
                                 f"{weight.n_outputs} x {weight.n_inputs}")
        if weight.n_states and weight.spectral_abscissa() >= 0:
            poles = weight.poles()
            raise StructureError(
                f"{label}: the weight has unstable or marginal poles "
                f"{[complex(p) for p in poles[poles.real >= 0]]}; a weight in series with the "
                "loop must be stable, since no controller can stabilize it (for the SOTAS "
                "template (s^2 + 2 xi w s + w^2)/s^2 use SotasTemplate, which builds W_z S from "
                "acceleration, velocity and position signals)")
        return weight
    arr = np.asarray(weight, dtype=float)
    if arr.ndim == 0:
        arr = arr * np.eye(size)
    elif arr.ndim == 1:
        arr = np.diag(arr)
    if arr.shape != (size, size) or not np.all(np.isfinite(arr)):
        raise StructureError(f"{label}: expected a scalar, {size} gains or a finite {size} x "
                             f"{size} matrix, found shape {arr.shape}")
    return System(np.zeros((0, 0)), np.zeros((0, size)), np.zeros((size, 0)), arr)


def highpass_weight(crossover: float, *, low_gain: float = 0.1, high_gain: float = 10.0,
                    order: int = 1) -> System:
    """A proper high-pass weight for roll-off requirements.

    ``W(s) = prod^order (h s + l a) / (s + a)`` with per-factor gains ``l = low_gain^(1/order)``,
    ``h = high_gain^(1/order)`` and ``a`` chosen so that ``|W(j crossover)| = 1``:
    ``a = crossover * sqrt((h^2 - 1) / (1 - l^2))``. Requires ``low_gain < 1 < high_gain``.
    A bound ``||W K S||_inf <= 1`` then asks the controller gain to fall below ``1/high_gain``
    well above ``crossover``.
    """
    if not (0 <= low_gain < 1 < high_gain and crossover > 0 and int(order) >= 1):
        raise StructureError(f"highpass_weight: expected crossover > 0, low_gain < 1 < "
                             f"high_gain, order >= 1; found crossover={crossover}, "
                             f"low_gain={low_gain}, high_gain={high_gain}, order={order}")
    order = int(order)
    lo, hi = low_gain ** (1 / order), high_gain ** (1 / order)
    a = crossover * np.sqrt((hi**2 - 1) / (1 - lo**2))
    # one factor (h s + l a)/(s + a): x' = -a x + u, y = (l - h) a x + h u
    factor = System([[-a]], [[1.0]], [[(lo - hi) * a]], [[hi]])
    sys = factor
    for _ in range(order - 1):
        sys = _cascade(sys, factor)
    return sys.rename(name="W_rolloff")


def _cascade(first: System, second: System) -> System:
    n1, n2 = first.n_states, second.n_states
    A = np.block([[first.A, np.zeros((n1, n2))], [second.B @ first.C, second.A]])
    B = np.vstack([first.B, second.B @ first.D])
    C = np.hstack([second.D @ first.C, second.C])
    return System(A, B, C, second.D @ first.D)


# ====================================================================== channel plants
def points(design: Plant, names: Sequence[str], kinds: Sequence[str], label: str) -> list[str]:
    out = []
    groups = {"w": design.w, "u": design.u, "y": design.y, "z": design.z}
    for n in names:
        found = [k for k in kinds if n in groups[k]]
        if not found:
            avail = {k: list(groups[k]) for k in kinds}
            raise ChannelError(f"{label}: unknown signal {n!r}; expected one of {avail}")
        out.append(found[0])
    return out


def channel_plant(design: Plant, inputs: Sequence[str], outputs: Sequence[str], *,
                  requirement: str, input_weight: Any = None, output_weight: Any = None,
                  input_map: np.ndarray | None = None, output_map: np.ndarray | None = None,
                  scale: float = 1.0, w_names: Sequence[str] | None = None,
                  z_names: Sequence[str] | None = None) -> Plant:
    """The channel plant from signal points of the design plant, weighted and scaled.

    The physical channel is ``z_phys = T(inputs -> outputs)``; the channel plant maps
    ``w_j -> z_j`` with ``w_phys = input_map W_i w_j`` and ``z_j = scale * W_o output_map z_phys``.
    """
    label = f"requirement {requirement!r}"
    ikind = points(design, inputs, ("w", "u", "y"), f"{label}: input")
    okind = points(design, outputs, ("z", "y", "u"), f"{label}: output")
    s = design.system
    col = {nm: i for i, nm in enumerate(s.inputs)}
    row = {nm: i for i, nm in enumerate(s.outputs)}
    B_in, D_in = _channel_inputs(s, inputs, ikind, col, row)
    ucols = [col[u] for u in design.u]
    C_out, D_out_w, D_out_u = _channel_outputs(design, outputs, okind, D_in, row, ucols)
    yrows = [row[y] for y in design.y]
    if input_map is not None:
        input_map = np.atleast_2d(np.asarray(input_map, dtype=float))
        if input_map.shape[0] != len(inputs):
            raise StructureError(f"{label}: input map must have {len(inputs)} rows, found "
                                 f"{input_map.shape}")
        B_in, D_in, D_out_w = B_in @ input_map, D_in @ input_map, D_out_w @ input_map
    if output_map is not None:
        output_map = np.atleast_2d(np.asarray(output_map, dtype=float))
        if output_map.shape[1] != len(outputs):
            raise StructureError(f"{label}: output map must have {len(outputs)} columns, found "
                                 f"{output_map.shape}")
        C_out, D_out_w, D_out_u = output_map @ C_out, output_map @ D_out_w, output_map @ D_out_u
    nw, nz = B_in.shape[1], C_out.shape[0]
    Wi = as_weight(input_weight, nw, f"{label}: input weight")
    Wo = as_weight(output_weight, nz, f"{label}: output weight")
    A, B2 = s.A, s.B[:, ucols]
    C2, D22 = s.C[yrows], s.D[np.ix_(yrows, ucols)]
    D21 = D_in[yrows]
    A, B1, B2, C1, C2, D11, D12, D21 = _weighted(A, B_in, B2, C_out, C2, D_out_w, D_out_u,
                                                 D21, Wi, Wo)
    C1, D11, D12 = scale * C1, scale * D11, scale * D12
    w_names = list(w_names) if w_names is not None else (
        [f"{requirement}:{nm}" for nm in inputs] if input_map is None
        else [f"{requirement}:w[{i}]" for i in range(nw)])
    z_names = list(z_names) if z_names is not None else (
        [f"{requirement}:{nm}" for nm in outputs] if output_map is None
        else [f"{requirement}:z[{i}]" for i in range(nz)])
    system = System(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                    np.block([[D11, D12], [D21, D22]]), w_names + list(design.u),
                    z_names + list(design.y), None, f"{design.name}:{requirement}")
    return Plant(system, w_names, design.u, z_names, design.y)


def _channel_inputs(s: System, inputs: Sequence[str], ikind: Sequence[str],
                    col: Mapping[str, int], row: Mapping[str, int]
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(B_in, D_in)``: how the channel inputs enter the states and every design output."""
    B_in = np.zeros((s.n_states, len(inputs)))
    D_in = np.zeros((s.n_outputs, len(inputs)))  # every design output, from the channel inputs
    for j, (nm, k) in enumerate(zip(inputs, ikind)):
        if k in ("w", "u"):
            B_in[:, j] = s.B[:, col[nm]]
            D_in[:, j] = s.D[:, col[nm]]
        else:                                    # sensor noise on a measurement
            D_in[row[nm], j] = 1.0
    return B_in, D_in


def _channel_outputs(design: Plant, outputs: Sequence[str], okind: Sequence[str],
                     D_in: np.ndarray, row: Mapping[str, int], ucols: Sequence[int]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(C_out, D_out_w, D_out_u)``: the channel outputs from the states, the channel inputs
    and the controls."""
    s = design.system
    C_out = np.zeros((len(outputs), s.n_states))
    D_out_w = np.zeros((len(outputs), D_in.shape[1]))
    D_out_u = np.zeros((len(outputs), len(design.u)))
    for i, (nm, k) in enumerate(zip(outputs, okind)):
        if k in ("z", "y"):
            C_out[i] = s.C[row[nm]]
            D_out_w[i] = D_in[row[nm]]
            D_out_u[i] = s.D[row[nm], ucols]
        else:                                    # the controller's output
            D_out_u[i, design.u.index(nm)] = 1.0
    return C_out, D_out_w, D_out_u


def _weighted(A, B1, B2, C1, C2, D11, D12, D21, Wi: System | None, Wo: System | None):
    """The generalized plant's matrices with the input weight in front of ``w`` and the
    output weight after ``z`` (states: plant, input weight, output weight)."""
    n = A.shape[0]
    if Wi is not None:   # w = Ci xi + Di w'
        ni = Wi.n_states
        A = np.block([[A, B1 @ Wi.C], [np.zeros((ni, n)), Wi.A]])
        B2 = np.vstack([B2, np.zeros((ni, B2.shape[1]))])
        C1, C2 = np.hstack([C1, D11 @ Wi.C]), np.hstack([C2, D21 @ Wi.C])
        B1 = np.vstack([B1 @ Wi.D, Wi.B])
        D11, D21 = D11 @ Wi.D, D21 @ Wi.D
    if Wo is not None:   # z' = Co xo + Do z
        no, nx = Wo.n_states, A.shape[0]
        A = np.block([[A, np.zeros((nx, no))], [Wo.B @ C1, Wo.A]])
        B1 = np.vstack([B1, Wo.B @ D11])
        B2 = np.vstack([B2, Wo.B @ D12])
        C2 = np.hstack([C2, np.zeros((C2.shape[0], no))])
        C1 = np.hstack([Wo.D @ C1, Wo.C])
        D11, D12 = Wo.D @ D11, Wo.D @ D12
    return A, B1, B2, C1, C2, D11, D12, D21
