"""Requirements: each one turns the design plant into weighted, normalized closed-loop channels.

A requirement receives the *design plant* (the plant seen by the tunable structure: disturbances
``w`` and performance outputs ``z`` of the user's plant, controls ``u`` = the structure's outputs,
measurements ``y`` = the structure's inputs, tuned plant-parameter channels among ``u``/``y``) and
returns :class:`Channel` objects. A channel's plant ``P_j`` has its own ``w_j -> z_j`` already
weighted and divided by the requirement's bound, so that

.. math::  \\gamma_j = \\| \\mathcal F_l(P_j, K(\\theta)) \\|_\\infty, \\qquad
           \\gamma_j \\le 1 \\text{ means the requirement is met},

and the tuning objective is ``max_j gamma_j`` (the paper's gamma_perf).

Signal points. Channel inputs and outputs are named points of the design plant: an input may be a
disturbance ``w`` (its plant column), a control ``u`` (an additive disturbance at the plant
input) or a measurement ``y`` (additive sensor noise, seen by the controller); an output may be a
performance output ``z``, a measurement ``y`` (the value the controller reads) or a control
``u`` (the controller's output). In a channel plant they are named ``"<requirement>:<point>"``.

SOTAS template (Second Order Template on Acceleration Sensitivity; Fezans, Alazard et al.;
Perez et al. 2016, eqs. 2-4). The template on the acceleration sensitivity is

.. math::  W_z(s) S_{\\ddot q}(s), \\qquad W_z(s) = \\frac{s^2 + 2\\xi\\omega s + \\omega^2}{s^2}.

``W_z`` has a double pole at ``s = 0``: as a weight filter in series with the loop it is an
unstable, uncontrollable part of the weighted plant, and no controller makes that channel stable
(:class:`HinfBound` rejects unstable weights for this reason). But if ``v`` and ``p`` are the
velocity and position whose derivatives are the acceleration ``a`` (``a = s v = s^2 p`` as
transfer functions from every input), then

.. math::  W_z(s)\\, a = a + 2\\xi\\omega\\, \\frac{a}{s} + \\omega^2 \\frac{a}{s^2}
           = a + 2\\xi\\omega\\, v + \\omega^2 p,

a *static* combination of three plant outputs: the weight's double pole at 0 cancels exactly
against the plant's rigid-body double integrator (it is never formed). The weighted channel is
proper (``a`` may have feedthrough) and stable whenever the closed loop is. :class:`SotasTemplate`
builds it this way and checks the kinematic relations on the plant (``H_v(s) = H_p(s) s``,
``H_a(s) = H_v(s) s`` at test points). For a rigid body ``J p'' = u + J w`` with the PD law
``u = -J(\\omega^2 p + 2\\xi\\omega v)`` one gets ``W_z S = 1``: the optimal gamma is 1.

Transport (paper eqs. 3-4). With the kinematic model ``a_P = phi_GP a_G`` of a rigid motion from
G to P, the template of G carried to P is the channel ``phi_GP^+ W_zG(a_P)`` (built from P's
acceleration, velocity and position with the same disturbance and normalization as at G): for a
rigid structure ``phi_GP^+ a_P = a_G`` and the norm is the same as at G, so any excess measures
the flexible motion at P (:meth:`SotasTemplate.transported_to`). A disturbance entering at P and
weighted at G uses an ``output_map`` (``phi_PG``) and P's own signals
(:meth:`SotasTemplate.transported_from`).

Parameter maximization (paper eq. 5, ``W_Delta``). For a normalized parameter ``delta`` in
``[-1, 1]`` the static channel ``z = W_Delta (w - w_delta)`` with ``z_delta = w`` closed by the
parameter block ``w_delta = delta z_delta`` has the constant transfer ``W_Delta (1 - delta)``:
its norm is 1 at ``delta = 0`` (nominal) and decreases as the parameter grows, so minimizing the
max of all channels pushes ``delta`` up until the performance channels balance it
(:class:`ParameterMaximization`; ``maximize=False`` gives ``W_Delta (1 + delta)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .errors import ChannelError, StructureError
from .plants import Plant
from .systems import System, append

__all__ = ["Channel", "Requirement", "HinfBound", "SotasTemplate", "ParameterMaximization",
           "ControllerRollOff", "as_weight", "highpass_weight", "channel_plant"]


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
def _points(design: Plant, names: Sequence[str], kinds: Sequence[str], label: str) -> list[str]:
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
    ikind = _points(design, inputs, ("w", "u", "y"), f"{label}: input")
    okind = _points(design, outputs, ("z", "y", "u"), f"{label}: output")
    s = design.system
    n = s.n_states
    col = {nm: i for i, nm in enumerate(s.inputs)}
    row = {nm: i for i, nm in enumerate(s.outputs)}
    nout = s.n_outputs
    B_in = np.zeros((n, len(inputs)))
    D_in = np.zeros((nout, len(inputs)))         # every design output, from the channel inputs
    for j, (nm, k) in enumerate(zip(inputs, ikind)):
        if k in ("w", "u"):
            B_in[:, j] = s.B[:, col[nm]]
            D_in[:, j] = s.D[:, col[nm]]
        else:                                    # sensor noise on a measurement
            D_in[row[nm], j] = 1.0
    ucols = [col[u] for u in design.u]
    C_out = np.zeros((len(outputs), n))
    D_out_w = np.zeros((len(outputs), len(inputs)))
    D_out_u = np.zeros((len(outputs), len(design.u)))
    for i, (nm, k) in enumerate(zip(outputs, okind)):
        if k in ("z", "y"):
            C_out[i] = s.C[row[nm]]
            D_out_w[i] = D_in[row[nm]]
            D_out_u[i] = s.D[row[nm], ucols]
        else:                                    # the controller's output
            D_out_u[i, design.u.index(nm)] = 1.0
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
    B1, C1, D11, D12 = B_in, C_out, D_out_w, D_out_u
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


# ====================================================================== requirements
class Requirement:
    """Base class: a named requirement producing one or more channels."""

    name: str

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        """The weighted, normalized channels on the design plant."""
        raise NotImplementedError

    def describe(self) -> str:
        return f"{type(self).__name__} {self.name!r}"


def _names(value: str | Sequence[str], label: str) -> tuple[str, ...]:
    out = (value,) if isinstance(value, str) else tuple(str(v) for v in value)
    if not out:
        raise StructureError(f"{label}: expected at least one signal name, found none")
    return out


def _check_bound(bound: float, label: str) -> float:
    bound = float(bound)
    if not (np.isfinite(bound) and bound > 0):
        raise StructureError(f"{label}: expected a positive finite bound, found {bound}")
    return bound


@dataclass(frozen=True, eq=False)
class HinfBound(Requirement):
    """``|| W_o T(inputs -> outputs) W_i ||_inf <= bound``.

    Parameters
    ----------
    inputs, outputs : sequence of str
        Signal points (see the module docstring).
    bound : float
        The normalization: the channel's gamma is the weighted norm divided by ``bound``.
    input_weight, output_weight : optional
        Stable weights (see :func:`as_weight`).
    name : str
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    bound: float = 1.0
    input_weight: Any = None
    output_weight: Any = None
    name: str = "hinf"

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", _names(self.inputs, f"requirement {self.name!r}"))
        object.__setattr__(self, "outputs", _names(self.outputs, f"requirement {self.name!r}"))
        object.__setattr__(self, "bound", _check_bound(self.bound, f"requirement {self.name!r}"))

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        p = channel_plant(design, self.inputs, self.outputs, requirement=self.name,
                          input_weight=self.input_weight, output_weight=self.output_weight,
                          scale=1.0 / self.bound)
        return (Channel(self.name, self.name, p),)


def _per_axis(value: float | Sequence[float], m: int, label: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (m,)) if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float)
    if arr.shape != (m,) or not np.all(np.isfinite(arr)):
        raise StructureError(f"{label}: expected a number or {m} numbers, found {value!r}")
    return np.array(arr)


@dataclass(frozen=True, eq=False)
class SotasTemplate(Requirement):
    """SOTAS template ``W_z S_qdd`` built from acceleration, velocity and position signals.

    Parameters
    ----------
    acceleration, velocity, position : sequence of str
        Plant outputs (``z`` or ``y``), one per axis of the point (same length ``m_P``), with
        ``a = s v = s^2 p`` from every input (checked unless ``check_kinematics=False``).
    disturbance : sequence of str
        Plant inputs where the acceleration perturbation enters.
    omega : float or sequence
        Template bandwidth(s) ``omega_req`` (rad/s), per template axis.
    xi : float or sequence
        Template damping ratio(s); default 0.7 (the paper does not give it; 0.7 is a
        well-damped second-order closed loop).
    output_map : array, shape (m, m_P), optional
        ``z = output_map (a + ...)``: the kinematic transport ``phi^+`` (default identity).
    disturbance_gain : "auto" or array, shape (n_disturbance, m)
        ``w_phys = gain w_j``. "auto" normalizes the high-frequency acceleration sensitivity to
        the identity: ``gain = pinv(map D_{a,w})`` computed on ``normalize_on`` (default: this
        template's own acceleration signals and map).
    normalize_on : (accelerations, map), optional
        Signals and map used by the "auto" gain (transported templates keep G's normalization).
    bound : float
    name : str
    """

    acceleration: tuple[str, ...]
    velocity: tuple[str, ...]
    position: tuple[str, ...]
    disturbance: tuple[str, ...]
    omega: Any
    xi: Any = 0.7
    output_map: Any = None
    disturbance_gain: Any = "auto"
    normalize_on: Any = None
    bound: float = 1.0
    check_kinematics: bool = True
    name: str = "sotas"

    def __post_init__(self) -> None:
        lab = f"requirement {self.name!r}"
        for attr in ("acceleration", "velocity", "position", "disturbance"):
            object.__setattr__(self, attr, _names(getattr(self, attr), f"{lab}: {attr}"))
        mp = len(self.acceleration)
        if len(self.velocity) != mp or len(self.position) != mp:
            raise StructureError(f"{lab}: expected as many velocity and position signals as "
                                 f"acceleration signals ({mp}), found {len(self.velocity)} and "
                                 f"{len(self.position)}")
        phi = np.eye(mp) if self.output_map is None else np.atleast_2d(
            np.asarray(self.output_map, dtype=float))
        if phi.shape[1] != mp:
            raise StructureError(f"{lab}: output map must have {mp} columns, found {phi.shape}")
        object.__setattr__(self, "output_map", phi)
        m = phi.shape[0]
        om = _per_axis(self.omega, m, f"{lab}: omega")
        xi = _per_axis(self.xi, m, f"{lab}: xi")
        if np.any(om <= 0) or np.any(xi <= 0):
            raise StructureError(f"{lab}: expected omega > 0 and xi > 0, found omega={om}, "
                                 f"xi={xi}")
        object.__setattr__(self, "omega", om)
        object.__setattr__(self, "xi", xi)
        object.__setattr__(self, "bound", _check_bound(self.bound, lab))

    @property
    def n_axes(self) -> int:
        return self.output_map.shape[0]

    def weight(self) -> list[System]:
        """The template weights ``W_z(s)`` per axis as systems *for display only* (they have a
        double pole at 0 and are never put in series with the loop)."""
        out = []
        for w, x in zip(self.omega, self.xi):
            out.append(System([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[w**2, 2 * x * w]],
                              [[1.0]]))
        return out

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        lab = f"requirement {self.name!r}"
        sigs = self.acceleration + self.velocity + self.position
        _points(design, sigs, ("z", "y"), f"{lab}: kinematic signal")
        _points(design, self.disturbance, ("w", "u"), f"{lab}: disturbance")
        if self.check_kinematics:
            _check_kinematics(design, self.acceleration, self.velocity, self.position, lab)
        phi, m = self.output_map, self.n_axes
        # z = a' + 2 xi w v' + w^2 p' with (a', v', p') = phi (a, v, p): one static map
        omap = np.hstack([phi, (2 * self.xi * self.omega)[:, None] * phi,
                          (self.omega**2)[:, None] * phi])
        gain = self._gain(design, m, lab)
        p = channel_plant(design, self.disturbance, sigs, requirement=self.name,
                          input_map=gain, output_map=omap, scale=1.0 / self.bound)
        return (Channel(self.name, self.name, p),)

    def _gain(self, design: Plant, m: int, lab: str) -> np.ndarray:
        if not (isinstance(self.disturbance_gain, str) and self.disturbance_gain == "auto"):
            g = np.atleast_2d(np.asarray(self.disturbance_gain, dtype=float))
            if g.shape != (len(self.disturbance), m):
                raise StructureError(f"{lab}: disturbance gain must have shape "
                                     f"({len(self.disturbance)}, {m}), found {g.shape}")
            return g
        accs, amap = (self.acceleration, self.output_map) if self.normalize_on is None else \
            (tuple(self.normalize_on[0]), np.atleast_2d(np.asarray(self.normalize_on[1], float)))
        s = design.system
        rows = s.output_index(accs)
        D = np.zeros((len(accs), len(self.disturbance)))
        for j, nm in enumerate(self.disturbance):
            D[:, j] = s.D[rows, s.input_index([nm])[0]]
        F = amap @ D
        sv = np.linalg.svd(F, compute_uv=False)
        if F.shape[0] > F.shape[1] or sv.size == 0 or sv[-1] <= 1e-12 * max(sv[0], 1e-300):
            raise StructureError(
                f"{lab}: cannot normalize the disturbance automatically: the acceleration "
                f"signals {list(accs)} have no full-rank direct feedthrough from "
                f"{list(self.disturbance)} (singular values {sv.tolist()}); give "
                "disturbance_gain explicitly")
        return np.linalg.pinv(F)

    def transported_to(self, phi_GP: Any, acceleration: Sequence[str],
                       velocity: Sequence[str], position: Sequence[str],
                       name: str | None = None) -> "SotasTemplate":
        """The template of this point carried to another point P (paper eq. 3).

        ``phi_GP`` maps this template's axes to P's signals (``a_P = phi_GP a_G`` for a rigid
        motion, shape ``(m_P, m)``); the new channel is ``phi_GP^+ W_zG(a_P)`` with the same
        disturbance, bandwidths and normalization as here.
        """
        phi = np.atleast_2d(np.asarray(phi_GP, dtype=float))
        if phi.shape != (len(_names(acceleration, "transport")), self.n_axes):
            raise StructureError(f"requirement {self.name!r}: phi_GP must have shape "
                                 f"({len(acceleration)}, {self.n_axes}), found {phi.shape}")
        norm = self.normalize_on or (self.acceleration, self.output_map)
        return SotasTemplate(tuple(acceleration), tuple(velocity), tuple(position),
                             self.disturbance, self.omega, self.xi, np.linalg.pinv(phi),
                             self.disturbance_gain, norm, self.bound, self.check_kinematics,
                             name or f"{self.name}@P")

    @staticmethod
    def transported_from(phi_PG: Any, acceleration: Sequence[str], velocity: Sequence[str],
                         position: Sequence[str], disturbance: Sequence[str], omega: Any,
                         xi: Any = 0.7, name: str = "sotas_from_P", **kw: Any
                         ) -> "SotasTemplate":
        """A disturbance entering at P, template of P, mapped to G by ``phi_PG`` (paper eq. 4).

        P's acceleration, velocity and position are weighted by ``W_zP`` and mapped by
        ``phi_PG`` (shape ``(m_G, m_P)``); "auto" normalization uses P's own signals.
        """
        phi = np.atleast_2d(np.asarray(phi_PG, dtype=float))
        return SotasTemplate(tuple(acceleration), tuple(velocity), tuple(position),
                             tuple(disturbance), omega, xi, phi, name=name, **kw)


def _check_kinematics(design: Plant, acc: Sequence[str], vel: Sequence[str],
                      pos: Sequence[str], label: str, rtol: float = 1e-6) -> None:
    """Check ``H_v(s) = s H_p(s)`` and ``H_a(s) = s H_v(s)`` at three test points."""
    s = design.system
    poles = s.poles()
    mags = np.abs(poles[np.abs(poles) > 1e-9])
    w0 = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    ia, iv, ip = (s.output_index(x) for x in (acc, vel, pos))
    for pt in (w0 * (0.13 + 0.71j), w0 * (0.05 + 1.9j), w0 * (0.3 + 0.37j)):
        H = s.evaluate(pt)
        for hi_name, lo_name, hi_rows, lo_rows in (("velocity", "position", iv, ip),
                                                   ("acceleration", "velocity", ia, iv)):
            hi, lo = H[hi_rows], pt * H[lo_rows]
            err = np.abs(hi - lo)
            tol = rtol * (np.abs(hi) + np.abs(lo)) + 1e-12 * (np.abs(H).max() + 1e-300)
            if np.any(err > tol):
                r, c = np.unravel_index(np.argmax(err - tol), err.shape)
                raise StructureError(
                    f"{label}: signal {[acc, vel, pos][0 if hi_name == 'acceleration' else 1][r]!r}"
                    f" ({hi_name}) is not the derivative of {lo_name} signal "
                    f"{(vel if lo_name == 'velocity' else pos)[r]!r} (input {s.inputs[c]!r}, "
                    f"s = {pt:.3g}: {hi[r, c]:.6g} vs s*H = {lo[r, c]:.6g}); the SOTAS channel "
                    "W_z S = a + 2 xi w v + w^2 p needs v = a/s and p = a/s^2")


@dataclass(frozen=True, eq=False)
class ParameterMaximization(Requirement):
    """Drive a tuned plant parameter up (or down): the paper's ``W_Delta`` channel.

    The channel's norm is ``weight * (1 - delta)`` (``maximize=True``) or
    ``weight * (1 + delta)``: 1 at the nominal value for ``weight = 1``, see the module
    docstring. The parameter must be tuned by a
    :class:`~lmi_codesign.tunable.PlantParameterBlock` of the structure.
    """

    parameter: str
    weight: float = 1.0
    maximize: bool = True
    name: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", f"{'max' if self.maximize else 'min'}_"
                                             f"{self.parameter}")
        w = float(self.weight)
        if not (np.isfinite(w) and w > 0):
            raise StructureError(f"requirement {self.name!r}: expected a positive weight, found "
                                 f"{self.weight}")
        object.__setattr__(self, "weight", w)

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        blocks = [b for b in getattr(structure, "parameter_blocks", ())
                  if b.parameter.name == self.parameter]
        if not blocks:
            tuned = [b.parameter.name for b in getattr(structure, "parameter_blocks", ())]
            raise StructureError(f"requirement {self.name!r}: parameter {self.parameter!r} is "
                                 f"not tuned by the structure (tuned parameters: {tuned}); add "
                                 "a PlantParameterBlock for it")
        blk = blocks[0]
        zin, wout = blk.inputs[0], blk.outputs[0]
        ny, nu = len(design.y), len(design.u)
        sign = -1.0 if self.maximize else 1.0
        D11 = np.array([[self.weight]])
        D12 = np.zeros((1, nu))
        D12[0, design.u.index(wout)] = sign * self.weight
        D21 = np.zeros((ny, 1))
        D21[design.y.index(zin), 0] = 1.0
        w, z = [f"{self.name}:w"], [f"{self.name}:z"]
        system = System(np.zeros((0, 0)), np.zeros((0, 1 + nu)), np.zeros((1 + ny, 0)),
                        np.block([[D11, D12], [D21, np.zeros((ny, nu))]]), w + list(design.u),
                        z + list(design.y), (), f"{design.name}:{self.name}")
        return (Channel(self.name, self.name, Plant(system, w, design.u, z, design.y)),)


@dataclass(frozen=True, eq=False)
class ControllerRollOff(Requirement):
    """Controller roll-off ``|| W_C K S ||_inf <= bound`` (or ``|| W_C K ||`` open loop).

    Parameters
    ----------
    weight : weight (see :func:`as_weight`), typically :func:`highpass_weight`.
    inputs : measurements where the noise enters (default: every measurement that is not a
        plant-parameter channel).
    outputs : controls whose roll-off is bounded (default: every control that is not a plant
        parameter channel).
    closed_loop : bool
        True: the closed-loop transfer from sensor noise to control (always finite for a
        stabilizing controller). False: the controller alone, through a static channel
        (requires a stable controller: an integrator makes it infinite).
    """

    weight: Any
    inputs: tuple[str, ...] | None = None
    outputs: tuple[str, ...] | None = None
    closed_loop: bool = True
    bound: float = 1.0
    name: str = "rolloff"

    def __post_init__(self) -> None:
        object.__setattr__(self, "bound", _check_bound(self.bound, f"requirement {self.name!r}"))

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        par_y = {s for b in getattr(structure, "parameter_blocks", ()) for s in b.inputs}
        par_u = {s for b in getattr(structure, "parameter_blocks", ()) for s in b.outputs}
        ins = tuple(self.inputs) if self.inputs is not None else tuple(
            y for y in design.y if y not in par_y)
        outs = tuple(self.outputs) if self.outputs is not None else tuple(
            u for u in design.u if u not in par_u)
        lab = f"requirement {self.name!r}"
        _points(design, ins, ("y",), f"{lab}: input (a measurement)")
        _points(design, outs, ("u",), f"{lab}: output (a control)")
        if self.closed_loop:
            p = channel_plant(design, ins, outs, requirement=self.name,
                              output_weight=self.weight, scale=1.0 / self.bound)
            return (Channel(self.name, self.name, p),)
        ny, nu = len(design.y), len(design.u)
        D21 = np.zeros((ny, len(ins)))
        for j, nm in enumerate(ins):
            D21[design.y.index(nm), j] = 1.0
        D12 = np.zeros((len(outs), nu))
        for i, nm in enumerate(outs):
            D12[i, design.u.index(nm)] = 1.0
        w = [f"{self.name}:{nm}" for nm in ins]
        z = [f"{self.name}:{nm}" for nm in outs]
        system = System(np.zeros((0, 0)), np.zeros((0, len(ins) + nu)),
                        np.zeros((len(outs) + ny, 0)),
                        np.block([[np.zeros((len(outs), len(ins))), D12],
                                  [D21, np.zeros((ny, nu))]]),
                        w + list(design.u), z + list(design.y), (), f"{design.name}:{self.name}")
        static = Plant(system, w, design.u, z, design.y)
        p = channel_plant(static, w, z, requirement=self.name, output_weight=self.weight,
                          scale=1.0 / self.bound, w_names=w, z_names=z)
        return (Channel(self.name, self.name, p),)
