"""Performance limits of a :class:`~lmi_codesign.synthesis.problem.TuningProblem`.

The joint bound ``max_j ||T_j|| >= ...`` needs channels that share one loop (same ``u``, ``y``
and ``P22``). A tuning problem's channel plants are all built from one design plant
(:func:`lmi_codesign.requirements.channels.channel_plant`: the design states first, then the
channel's input- and output-weight states), so :func:`combined_plant` stacks them on *one* copy
of the design states: ``w`` and ``z`` are the concatenation of the channels' disturbances and
performance outputs and channel ``j`` is the ``(z_j, w_j)`` block of ``F_l(P, K)``.

The stacking is checked exactly on the float data, not by comparing transfers at a few
frequencies: each channel plant's top-left blocks must equal the design plant's bit for bit
(``A``, ``B2``, ``C2``, ``D22``; measurements must not read weight states), and in the
combined realization, for inputs ``(w_j, u)`` and outputs ``(z_j, y)``, every state that is
structurally both reachable and observable (exact zero pattern) must be a state of the design
or of channel ``j``. The sub-realization on those states is the channel plant itself, so the
transfers are equal (Kalman's structural decomposition); a channel that fails is refused with
a :class:`~lmi_codesign.errors.StructureError` naming it.

Integral loops (DC floor): every PI/PID block of the structure realizes an integrator
``x_i' = e`` of its input ``e = y_I`` whose state drives only its own output ``u_I``
(:mod:`lmi_codesign.tunable.blocks`); in an internally stable closed loop that state has a
finite steady state, hence ``y_I = 0`` at DC for *every* admissible controller (the integral
gain bounds only keep the designs away from marginal stability).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ...errors import StructureError
from ...plants import Plant
from ..problem import TuningProblem
from ...systems import System
from ...tunable.blocks import PI, PID
from ...certify.limits import LimitOptions, PerformanceLimit, performance_limit

__all__ = ["combined_plant", "integral_loops", "problem_limit", "gap_reference"]


def _reach(A: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Structurally reachable states: closure of ``seeds`` under ``A``'s nonzero pattern."""
    G = A != 0
    r = seeds.copy()
    while True:
        new = r | np.any(G[:, r], axis=1)
        if np.array_equal(new, r):
            return r
        r = new


def _check_on_design(design: Plant, names: list[str], plants: list[Plant]) -> None:
    """Each channel plant must be built on the design plant: same loop signals and, bit for
    bit, the design blocks ``A``, ``B2``, ``C2``, ``D22`` (measurements read no weight state)."""
    n = design.n_states
    Ad, B2d, C2d, D22d = design.A, design.B2, design.C2, design.D22
    for c, p in zip(names, plants):
        lab = f"channel {c!r}"
        if p.n_states < n or tuple(p.u) != tuple(design.u) or tuple(p.y) != tuple(design.y):
            raise StructureError(f"{lab}: its plant is not built on the design plant ({n} "
                                 f"design states, u {list(design.u)}, y {list(design.y)}; "
                                 f"found {p.n_states} states, u {list(p.u)}, y {list(p.y)}); "
                                 "a static or open-loop channel has no common loop, leave it "
                                 "out with channels=")
        checks = {"A (design block)": np.array_equal(p.A[:n, :n], Ad),
                  "B2 (design rows)": np.array_equal(p.B2[:n], B2d),
                  "C2 (design columns)": np.array_equal(p.C2[:, :n], C2d),
                  "C2 (weight columns are zero)": not np.any(p.C2[:, n:]),
                  "D22": np.array_equal(p.D22, D22d)}
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            raise StructureError(f"{lab}: its plant differs from the design plant in {bad}; "
                                 "the channels do not provably share one loop")


def _stack(design: Plant, plants: list[Plant]):
    """The stacked blocks ``(A, B1, B2, C1, C2, D11, D12, D21)`` on one copy of the design
    states, and each channel's ``(states, w indices, z indices)``."""
    n = design.n_states
    extra = [p.n_states - n for p in plants]
    N = n + sum(extra)
    offs = np.cumsum([n] + extra)[:-1]
    nws = [len(p.w) for p in plants]
    nzs = [len(p.z) for p in plants]
    woff = np.cumsum([0] + nws)[:-1]
    zoff = np.cumsum([0] + nzs)[:-1]
    nw, nz, nu, ny = sum(nws), sum(nzs), len(design.u), len(design.y)
    A = np.zeros((N, N))
    B1 = np.zeros((N, nw))
    B2 = np.zeros((N, nu))
    C1 = np.zeros((nz, N))
    D11 = np.zeros((nz, nw))
    D12 = np.zeros((nz, nu))
    D21 = np.zeros((ny, nw))
    A[:n, :n], B2[:n] = design.A, design.B2
    C2 = np.zeros((ny, N))
    C2[:, :n] = design.C2
    states = []
    for j, p in enumerate(plants):
        s = list(range(n)) + list(range(offs[j], offs[j] + extra[j]))
        wj = list(range(woff[j], woff[j] + nws[j]))
        zj = list(range(zoff[j], zoff[j] + nzs[j]))
        A[np.ix_(s, s)] = p.A
        B1[np.ix_(s, wj)] = p.B1
        B2[s] = p.B2
        C1[np.ix_(zj, s)] = p.C1
        D11[np.ix_(zj, wj)] = p.D11
        D12[zj] = p.D12
        D21[:, wj] = p.D21
        states.append((s, wj, zj))
    return (A, B1, B2, C1, C2, D11, D12, D21), states


def _check_stacked(names: list[str], plants: list[Plant], blocks, states) -> None:
    """Exact check: the ``(w_j, u) -> (z_j, y)`` sub-plant is channel ``j``'s own realization,
    and no other state is structurally reachable and observable for these signals."""
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    for c, p, (s, wj, zj) in zip(names, plants, states):
        same = (np.array_equal(A[np.ix_(s, s)], p.A) and np.array_equal(B1[np.ix_(s, wj)], p.B1)
                and np.array_equal(B2[s], p.B2) and np.array_equal(C1[np.ix_(zj, s)], p.C1)
                and np.array_equal(C2[:, s], p.C2) and np.array_equal(D11[np.ix_(zj, wj)], p.D11)
                and np.array_equal(D12[zj], p.D12) and np.array_equal(D21[:, wj], p.D21))
        seeds = np.any(np.hstack([B1[:, wj], B2]) != 0, axis=1)
        obs_seeds = np.any(np.vstack([C1[zj], C2]) != 0, axis=0)
        both = _reach(A, seeds) & _reach(A.T, obs_seeds)
        outside = sorted(set(np.flatnonzero(both)) - set(s))
        if not same or outside:
            raise StructureError(f"channel {c!r}: the stacked plant does not reproduce its "
                                 f"channel plant exactly (states {outside[:5]} of other channels"
                                 " are reachable and observable)" if outside else
                                 f"channel {c!r}: the stacked blocks differ from its plant")


def combined_plant(problem: TuningProblem, channels: Sequence[str] | None = None
                   ) -> tuple[Plant, list[tuple[str, list[str], list[str]]]]:
    """One plant for the channels of ``problem`` and its channel map (module docstring).

    Parameters
    ----------
    problem : TuningProblem
    channels : sequence of str, optional
        Channel names to keep (default: all).

    Returns
    -------
    (Plant, list of (name, z names, w names))

    Raises
    ------
    StructureError
        Tuned plant parameters, unknown channel names, or a channel plant that is not built
        on the design plant (the error names the channel and the block).
    """
    design = problem.design
    tuned = design.metadata.get("tuned_parameters") or []
    if tuned:
        raise StructureError(f"problem {problem.name!r}: plant parameters {list(tuned)} are "
                             "tuned by the structure; a limit for every controller needs them "
                             "fixed (build the problem with fixed_parameters, e.g. "
                             "ElmoDesignOptions(tune_mass=False))")
    names = list(problem.channel_names) if channels is None else list(channels)
    unknown = [c for c in names if c not in problem.channel_names]
    if unknown or not names:
        raise StructureError(f"problem {problem.name!r}: unknown channels {unknown}; channels: "
                             f"{list(problem.channel_names)}")
    plants = [problem.channel(c).plant for c in names]
    _check_on_design(design, names, plants)
    blocks, states = _stack(design, plants)
    _check_stacked(names, plants, blocks, states)
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    w_names, z_names, cmap = [], [], []
    for c, p in zip(names, plants):
        wn = [f"{c}/{x}" for x in p.w]
        zn = [f"{c}/{x}" for x in p.z]
        w_names += wn
        z_names += zn
        cmap.append((c, zn, wn))
    sys = System(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                 np.block([[D11, D12], [D21, design.D22]]), w_names + list(design.u),
                 z_names + list(design.y), None, f"{problem.name}:combined")
    plant = Plant(sys, w_names, design.u, z_names, design.y,
                  metadata={"source": f"channels {names} of tuning problem {problem.name!r}"})
    return plant, cmap


def integral_loops(problem: TuningProblem) -> list[tuple[str, str]]:
    """``(measurement, control)`` of every PI/PID block of the structure (module docstring).

    Raises ``StructureError`` when two integral blocks share a measurement or a control (the
    DC floor then has no unique steady state to build on).
    """
    loops = [(b.inputs[0], b.outputs[0]) for b in problem.structure.blocks
             if isinstance(b, (PI, PID))]
    ys, us = [y for y, _ in loops], [u for _, u in loops]
    if len(set(ys)) != len(ys) or len(set(us)) != len(us):
        raise StructureError(f"problem {problem.name!r}: integral blocks {loops} share a "
                             "measurement or a control; no DC floor")
    return loops


def problem_limit(problem: TuningProblem, channels: Sequence[str] | None = None,
                  options: LimitOptions | None = None, *, dc_floor: bool = True
                  ) -> PerformanceLimit:
    """The proven limit of ``problem``'s objective ``max_j gamma_j`` for every controller.

    With ``dc_floor`` (default) and PI/PID blocks in the structure, the DC floor of their
    integral loops is a candidate too: when it wins, the bound holds for every controller with
    those integrators (every controller of the structure) and ``assumption`` says so.
    """
    plant, cmap = combined_plant(problem, channels)
    loops = integral_loops(problem) if dc_floor else []
    return performance_limit(plant, cmap, options, integral_loops=loops or None)


def gap_reference(limit: PerformanceLimit | None, gamma_full: float | None
                  ) -> tuple[float | None, str]:
    """The larger of the proven limit and the full-order LMI value, and which one it is.

    Both are lower bounds of the norm a controller of the compared class can reach (the limit
    for every controller under its ``assumption``, ``gamma_full`` for controllers of order
    ``<= n``), so gaps ``gamma / reference - 1`` are taken from the larger one. Returns
    ``(None, "none")`` when neither is available.
    """
    lim = limit.gamma_lo_any_controller if (limit is not None and limit.certified) else None
    if lim is None and gamma_full is None:
        return None, "none"
    if gamma_full is None or (lim is not None and lim >= gamma_full):
        return lim, "limit (proven for every controller)"
    return float(gamma_full), "full-order LMI value"
