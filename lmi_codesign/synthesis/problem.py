"""The tuning problem: channel plants, closed loops, norms, peaks and exact gradients.

For each channel plant ``P_j`` (``w_j -> z_j`` weighted and normalized, controls ``u`` and
measurements ``y`` shared with the structure) the controller states are absorbed into the plant
(the augmentation of Gahinet & Apkarian, IJRNC 4(4), 1994, eq. (2.2)), so that the controller
is the *static* realization matrix ``M = [[A_K, B_K], [C_K, D_K]]`` closed around the augmented
plant

.. math::

    \\tilde A = \\mathrm{diag}(A, 0_k),\\; \\tilde B_2 = \\begin{bmatrix}0 & B_2\\\\ I_k & 0
    \\end{bmatrix},\\; \\tilde C_2 = \\begin{bmatrix}0 & I_k\\\\ C_2 & 0\\end{bmatrix},\\;
    \\tilde D_{12} = [0\\; D_{12}],\\; \\tilde D_{21} = \\begin{bmatrix}0\\\\ D_{21}
    \\end{bmatrix},\\; \\tilde D_{22} = \\mathrm{diag}(0, D_{22}).

With ``L = (I - M D22~)^{-1}`` and ``R = (I - D22~ M)^{-1}`` (``L M = M R``):
``A_cl = A~ + B2~ L M C2~``, ``B_cl = B1~ + B2~ L M D21~``, ``C_cl = C1~ + D12~ L M C2~``,
``D_cl = D11 + D12~ L M D21~``. A perturbation ``dM`` changes the closed loop by
``dT = T_zr dM T_yw`` (first order, exact for the lower LFT), where ``T_zr`` is the closed-loop
transfer from an input added to the controller output (``B2~ L``, ``D12~ L``) and ``T_yw`` the one
from ``w`` to the controller input (``R C2~``, ``R D21~``). Hence, at a peak ``(omega, u, v)``
with ``T(j omega) v = sigma u`` (Apkarian & Noll, IEEE TAC 51(1), 2006, sec. III):

.. math::  \\frac{\\partial \\sigma}{\\partial M} = \\mathrm{Re}\\big(\\bar a\\, b^T\\big),\\quad
           a = T_{zr}(j\\omega)^H u,\\quad b = T_{yw}(j\\omega) v,

and ``d sigma / d theta_i = <dsigma/dM, dM/dtheta_i>`` by the chain rule through each block's
realization. The same algebra gives ``dA_cl = B2~ L dM R C2~``, hence the gradient of the real
part of a simple eigenvalue with right/left eigenvectors ``r``, ``l``:
``Re(p^H dM q)`` with ``p = (B2~ L)^H l / conj(l^H r)``, ``q = R C2~ r`` (used by the
stabilization phase).

A block takes part in a channel only if it both reads a signal the channel plant drives and
drives a signal the channel plant reads; the other blocks contribute nothing to that channel's
transfer and are left out of its closed loop (a PID integrator must not make a static
parameter channel "unstable").
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import ChannelError, StructureError
from ..norms import D_MARGIN, hinf_norm
from ..plants import Plant
from ..requirements import Channel, HinfBound, Requirement
from ..systems import System
from ..tunable.structure import ControllerStructure
from ._hinf import hinf_fast, make_evaluator
from ._lu import lu_factor, lu_solve
from ._second_order import channel_jacobian, peak_hessian_exact
from .channels import ChannelModel, _Closed, design_plant
from .tolerances import (CONJUGATE_TOL, DEFECTIVE_TOL, HESSIAN_FREQ_STEP, HESSIAN_REL_STEP,
                         HINF_RTOL, LEVEL_RTOL, SAME_FREQ_ATOL, SAME_FREQ_RTOL)

__all__ = ["TuningProblem", "Evaluation", "ChannelEvaluation", "Peak", "ChannelModel",
           "design_plant"]

log = logging.getLogger(__name__)


# ====================================================================== evaluation results
@dataclass(frozen=True, eq=False)
class Peak:
    """A (local) peak of a channel's largest singular value, with its gradient.

    ``frequency`` in rad/s (``inf`` for the feedthrough); ``gradient`` is ``d value/d theta``
    (of ``sigma_i(T(j frequency))`` for the singular-vector pair used).
    """

    channel: int
    frequency: float
    value: float
    gradient: np.ndarray
    index: int = 0


@dataclass(frozen=True, eq=False)
class ChannelEvaluation:
    """Norm of one channel at a parameter vector."""

    name: str
    requirement: str
    value: float
    peak_frequency: float
    stable: bool
    spectral_abscissa: float
    peaks: tuple[Peak, ...]


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Result of :meth:`TuningProblem.evaluate`.

    Attributes
    ----------
    theta : ndarray
    objective : float
        ``max_j gamma_j`` (``inf`` if a channel's closed loop is unstable).
    channels : tuple of ChannelEvaluation
    peaks : tuple of Peak
        Every peak computed (empty without gradients).
    gradient : ndarray or None
        Gradient of the objective at its top peak (None without gradients or when unstable).
    """

    theta: np.ndarray
    objective: float
    channels: tuple[ChannelEvaluation, ...]
    peaks: tuple[Peak, ...]
    gradient: np.ndarray | None

    @property
    def values(self) -> tuple[float, ...]:
        return tuple(c.value for c in self.channels)

    @property
    def stable(self) -> bool:
        return all(c.stable for c in self.channels)

    def gradients(self) -> list[np.ndarray]:
        return [p.gradient for p in self.peaks]


def _finite(cl) -> bool:
    """True when every matrix of the closed-loop data ``cl`` is finite."""
    return all(np.all(np.isfinite(X)) for X in (cl.A, cl.B, cl.C, cl.D, cl.Br, cl.Dzr, cl.Cy,
                                                cl.Dyw))


def _same_frequency(a: float, b: float, rtol: float = SAME_FREQ_RTOL) -> bool:
    if not (np.isfinite(a) and np.isfinite(b)):
        return a == b
    return abs(a - b) <= rtol * max(abs(a), abs(b)) + SAME_FREQ_ATOL


# ====================================================================== the problem
class TuningProblem:
    """Structured H-infinity tuning problem: plant, controller structure, requirements.

    Parameters
    ----------
    plant : Plant
    structure : ControllerStructure
    requirements : sequence of Requirement, optional
        Default: one :class:`~lmi_codesign.requirements.base.HinfBound` on all ``w -> z`` of the
        plant (the standard problem).
    fixed_parameters : mapping, optional
        Physical values at which untuned plant parameters are closed (nominal by default).
    hinf_rtol : float
        Relative tolerance of the norm computations in the optimizer.
    fast_norm : bool
        Use the warm-started norm of :mod:`lmi_codesign.synthesis._hinf` (seeded with the peak
        frequencies of the last evaluation with peaks) instead of
        :func:`lmi_codesign.norms.hinf_norm`. Both are floating-point estimates.
    name : str, optional

    Raises
    ------
    StructureError, ChannelError
        For blocks whose signals the plant lacks, unknown channel signals, duplicated channel
        or requirement names.
    """

    def __init__(self, plant: Plant, structure: ControllerStructure,
                 requirements: Sequence[Requirement] | None = None, *,
                 fixed_parameters: Mapping[str, float] | None = None, hinf_rtol: float = HINF_RTOL,
                 fast_norm: bool = True, name: str | None = None) -> None:
        if not isinstance(plant, Plant):
            raise StructureError(f"tuning problem: expected a Plant, found "
                                 f"{type(plant).__name__}")
        if not isinstance(structure, ControllerStructure):
            raise StructureError(f"tuning problem: expected a ControllerStructure, found "
                                 f"{type(structure).__name__}")
        if not hinf_rtol > 0:
            raise StructureError(f"tuning problem: expected hinf_rtol > 0, found {hinf_rtol}")
        self.plant = plant
        self.structure = structure
        self.name = name or plant.name or "problem"
        self.hinf_rtol = float(hinf_rtol)
        self.design = design_plant(plant, structure, fixed_parameters)
        self.fixed_parameters = dict(fixed_parameters or {})
        reqs = tuple(requirements) if requirements is not None else (
            HinfBound(self.design.w, self.design.z, name="hinf"),)
        if not reqs:
            raise StructureError("tuning problem: expected at least one requirement")
        rnames = [r.name for r in reqs]
        dup = sorted({n for n in rnames if rnames.count(n) > 1})
        if dup:
            raise StructureError(f"tuning problem: requirement names {dup} are used more than "
                                 "once")
        self.requirements = reqs
        channels: list[Channel] = []
        for r in reqs:
            if not isinstance(r, Requirement):
                raise StructureError(f"tuning problem: expected Requirement objects, found "
                                     f"{type(r).__name__}")
            channels += list(r.channels(self.design, structure))
        cnames = [c.name for c in channels]
        dup = sorted({n for n in cnames if cnames.count(n) > 1})
        if dup:
            raise ChannelError(f"tuning problem: channel names {dup} are used more than once")
        self.channels = tuple(ChannelModel.build(c, structure) for c in channels)
        used = {b for ch in self.channels for b in ch.assembly.blocks}
        for b, blk in enumerate(structure.blocks):
            if b not in used:
                log.warning("block %r takes part in no channel: its parameters have no effect",
                            blk.name)
        self.fast_norm = bool(fast_norm)
        self._nonaffine = frozenset(b for b, blk in enumerate(structure.blocks)
                                    if blk.affine() is None)
        self._cache_key: bytes | None = None
        self._cache: tuple | None = None
        self._warm: list | None = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_cache_key"] = None
        state["_cache"] = None
        state["_warm"] = None
        return state

    # ------------------------------------------------------------------ basics
    @property
    def n_parameters(self) -> int:
        return self.structure.n_parameters

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return self.structure.parameter_names

    @property
    def channel_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.channels)

    def channel_plants(self) -> list[Plant]:
        """The weighted channel plants ``P_j`` (one per requirement channel)."""
        return [c.plant for c in self.channels]

    def channel(self, name: str) -> ChannelModel:
        """The channel called ``name`` (ChannelError if unknown)."""
        for c in self.channels:
            if c.name == name:
                return c
        raise ChannelError(f"tuning problem {self.name!r}: no channel named {name!r}; channels: "
                           f"{list(self.channel_names)}")

    def _closed_all(self, theta: Sequence[float]):
        t = self.structure.check_theta(theta)
        key = t.tobytes()
        if key == self._cache_key and self._cache is not None:
            return self._cache
        mats = self.structure.block_matrices(t)
        closed = []
        for ch in self.channels:
            closed.append(ch.closed(ch.assembly.matrix(mats)))
        self._cache_key, self._cache = key, (t, closed, {})
        return self._cache

    def closed_loops(self, theta: Sequence[float]) -> list[System]:
        """The closed-loop systems ``w_j -> z_j`` (one per channel)."""
        _, closed, _ = self._closed_all(theta)
        return [cl.system(ch) for cl, ch in zip(closed, self.channels)]

    def controller(self, theta: Sequence[float], name: str = "K") -> System:
        """The augmented controller (all blocks)."""
        return self.structure.controller(theta, name)

    # ------------------------------------------------------------------ norms
    def _norms(self, theta):
        t, closed, memo = self._closed_all(theta)
        if "norms" not in memo:
            if self.fast_norm:
                warm = self._warm or [() for _ in self.channels]
                norms = [hinf_fast(cl.A, cl.B, cl.C, cl.D, rtol=self.hinf_rtol, warm=wj)
                         for cl, wj in zip(closed, warm)]
            else:   # (hinf_fast returns a failed evaluation, inf, for non-finite loops)
                norms = [hinf_norm(cl.system(ch), rtol=self.hinf_rtol) if _finite(cl) else
                         hinf_fast(cl.A, cl.B, cl.C, cl.D) for cl, ch in zip(closed, self.channels)]
            memo["norms"] = norms
        return t, closed, memo["norms"]

    def objective(self, theta: Sequence[float]) -> float:
        """``max_j gamma_j`` (``inf`` when a closed loop is unstable)."""
        _, _, norms = self._norms(theta)
        return max(h.value for h in norms)

    def evaluate(self, theta: Sequence[float], *, gradients: bool = True,
                 peak_tol: float | None = None) -> Evaluation:
        """Norms, peaks and exact gradients at ``theta``.

        Parameters
        ----------
        gradients : bool
            Compute the gradient at each channel's top peak (and, with ``peak_tol``, at the
            other active peaks).
        peak_tol : float, optional
            Also return every local peak (of every channel, and every singular value) whose
            value is at least ``(1 - peak_tol) * objective``; they are located with the
            Hamiltonian level set at that level
            (:meth:`lmi_codesign.synthesis._hinf.ResponseEvaluator.crossings`).
        """
        t, closed, norms = self._norms(theta)
        f = max(h.value for h in norms)
        jac = self.structure.block_jacobians(t) if gradients and np.isfinite(f) else None
        chans, allpeaks = [], []
        for j, (ch, cl, h) in enumerate(zip(self.channels, closed, norms)):
            peaks: list[Peak] = []
            if jac is not None:
                peaks.append(self._peak(j, ch, cl, h.peak_frequency, h.u, h.v, h.value, jac))
                if peak_tol is not None and peak_tol > 0:
                    peaks += self._other_peaks(j, ch, cl, h, (1.0 - peak_tol) * f, jac)
            chans.append(ChannelEvaluation(ch.name, ch.requirement, float(h.value),
                                           float(h.peak_frequency), bool(h.stable),
                                           float(h.spectral_abscissa), tuple(peaks)))
            allpeaks += peaks
        grad = None
        if jac is not None:
            top = int(np.argmax([c.value for c in chans]))
            grad = chans[top].peaks[0].gradient
        if peak_tol is not None and jac is not None:
            self._warm = [tuple(sorted({p.frequency for p in c.peaks if np.isfinite(p.frequency)}))
                          for c in chans]
        return Evaluation(t, float(f), tuple(chans), tuple(allpeaks), grad)

    def _gradient_M(self, ch: ChannelModel, cl: _Closed, w: float, u: np.ndarray,
                    v: np.ndarray) -> np.ndarray:
        nx = cl.A.shape[0]
        if nx == 0 or not np.isfinite(w):
            a = cl.Dzr.conj().T @ u
            b = cl.Dyw @ v
        else:
            lu = lu_factor(1j * w * np.eye(nx) - cl.A)
            b = cl.Cy @ lu_solve(lu, cl.B @ v) + cl.Dyw @ v
            a = cl.Br.conj().T @ lu_solve(lu, cl.C.conj().T @ u, trans=2) + cl.Dzr.conj().T @ u
        return np.real(np.outer(a.conj(), b))

    def _peak(self, j, ch, cl, w, u, v, value, jac, index: int = 0) -> Peak:
        G = self._gradient_M(ch, cl, w, np.asarray(u, complex), np.asarray(v, complex))
        g = ch.assembly.gradient(G, jac, self.structure.slices, self.n_parameters)
        return Peak(j, float(w), float(value), g, index)

    def _sigma(self, cl: _Closed, w: float) -> np.ndarray:
        nx = cl.A.shape[0]
        if nx == 0 or not np.isfinite(w):
            return cl.D.astype(complex)
        return cl.C @ np.linalg.solve(1j * w * np.eye(nx) - cl.A, cl.B.astype(complex)) + cl.D

    def _other_peaks(self, j, ch, cl, h, level, jac) -> list[Peak]:
        """Local peaks at or above ``level`` other than the top one, and the other singular
        values at or above ``level`` at every peak.

        The super-level set ``{omega: sigma_max > level}`` is a union of intervals bounded by
        the Hamiltonian crossings; each interval is sampled on a grid and every local maximum of
        the samples is refined (an interval may hold several peaks), see
        :meth:`lmi_codesign.synthesis._hinf.ResponseEvaluator.local_peaks`. The Hamiltonian
        test needs a level above ``sigma_max(D)``: when the feedthrough itself is within the
        tolerance, the peak at infinite frequency is a bundle element, and the finite peaks
        between ``level`` and ``sigma_max(D)`` are searched on a grid over the poles'
        frequencies (:meth:`~lmi_codesign.synthesis._hinf.ResponseEvaluator.grid_peaks`).
        Without both, a function whose maximum switches between DC and infinity (AC4) had a
        one-element bundle at each iterate and zigzagged for hundreds of iterations.
        """
        out: list[Peak] = []
        if not (h.stable and h.value > level):
            return out
        wp = h.peak_frequency
        cands = [wp]
        nx = cl.A.shape[0]
        dn = float(np.linalg.norm(cl.D, 2)) if cl.D.size else 0.0
        if np.isfinite(wp) and dn >= level:
            cands.append(np.inf)
        lev = max(level, dn * (1 + D_MARGIN))
        ev = getattr(h, "evaluator", None)
        if nx:
            if ev is None:
                ev = make_evaluator(cl.A, cl.B, cl.C, cl.D)
            found = []
            if lev < h.value * (1 - LEVEL_RTOL):
                try:
                    freqs = ev.crossings(lev)
                except (ValueError, np.linalg.LinAlgError):
                    freqs = None
                freqs = np.zeros(0) if freqs is None else np.sort(freqs)
                edges = [0.0] + [float(x) for x in freqs if x > 0]
                if np.isfinite(wp) and wp >= edges[-1]:
                    edges.append(2.0 * wp + 1.0)     # a peak beyond the last crossing
                found += ev.local_peaks(edges, lev)
            if lev > level:
                found += ev.grid_peaks(level)
            for w, _ in found:
                if not any(_same_frequency(w, wc) for wc in cands):
                    cands.append(w)
        for k, w in enumerate(cands):
            U, s, Vh = np.linalg.svd(self._sigma(cl, w))
            first = 1 if k == 0 else 0          # the top pair of the top peak is already in
            for i in range(first, s.size):
                if s[i] < level:
                    break
                out.append(self._peak(j, ch, cl, w, U[:, i], Vh[i].conj(), s[i], jac, i))
        return out

    # ------------------------------------------------------------------ second order
    def _fixed_frequency(self, j: int, mats, jacs, w: float, k: int) -> tuple[float, np.ndarray]:
        """``(sigma_k(T_j(j w)), d sigma_k / d theta)`` at a fixed frequency."""
        ch = self.channels[j]
        cl = ch.closed(ch.assembly.matrix(mats))
        U, s, Vh = np.linalg.svd(self._sigma(cl, w))
        G = self._gradient_M(ch, cl, w, U[:, k], Vh[k].conj())
        return float(s[k]), ch.assembly.gradient(G, jacs, self.structure.slices,
                                                 self.n_parameters)

    def peak_hessian(self, theta: Sequence[float], peak: Peak, *,
                     rel_step: float = HESSIAN_REL_STEP,
                     freq_step: float = HESSIAN_FREQ_STEP, exact: bool = True) -> np.ndarray:
        r"""Hessian of the peak function ``f(theta) = max_w sigma(T(j w, theta))`` near ``peak``.

        With ``phi(w, theta) = sigma_k(T(j w, theta))`` and the peak frequency following theta
        (``phi_w = 0``), the implicit function theorem gives

        .. math::  \nabla^2 f = \nabla^2_{\theta\theta}\phi
                   - \frac{\nabla_\theta \phi_w\, \nabla_\theta \phi_w^T}{\phi_{ww}}

        (the second term is positive semidefinite at a maximum, ``phi_ww < 0``); at ``w = 0``
        and ``w = inf`` the frequency term vanishes (``phi`` is even in ``w``, or constant).
        ``exact`` (default): the second derivatives of :mod:`._second_order` (one LU per
        peak; blocks that are not affine in their parameters add a forward difference of
        their Jacobian, step ``rel_step * max(1, |theta_i|)``). Where the singular value is
        repeated, and with ``exact=False``: forward differences of the exact fixed-frequency
        gradient (each block's realization and Jacobian recomputed) and central differences
        in frequency (relative step ``freq_step``).
        """
        t = self.structure.check_theta(theta)
        st = self.structure
        mats = st.block_matrices(t)
        jacs = st.block_jacobians(t)
        if exact:
            H = self._peak_hessian_exact(t, mats, jacs, peak, rel_step)
            if H is not None:
                return H
        return self._peak_hessian_fd(t, mats, jacs, peak, rel_step, freq_step)

    def _peak_hessian_exact(self, t, mats, jacs, peak: Peak, rel_step: float):
        st = self.structure
        j = peak.channel
        ch = self.channels[j]
        asm = ch.assembly
        M = asm.matrix(mats)
        cl = ch.closed(M)
        if ch.has_d22:
            Dyr = np.linalg.solve(np.eye(ch.D22.shape[0]) - ch.D22 @ M, ch.D22)
        else:
            Dyr = np.zeros(ch.D22.shape)
        JM = channel_jacobian(asm, jacs, st.slices, self.n_parameters)
        nonaff = [(b, r, c) for b, r, c in zip(asm.blocks, asm.rows, asm.cols)
                  if b in self._nonaffine]
        extra = None
        if nonaff:
            def extra(G: np.ndarray) -> np.ndarray:
                p = self.n_parameters
                Hx = np.zeros((p, p))
                for b, r, c in nonaff:
                    sl, blk = st.slices[b], st.blocks[b]
                    Gb = G[np.ix_(r, c)]
                    for i in range(sl.start, sl.stop):
                        h = rel_step * max(1.0, abs(t[i]))
                        t2 = t.copy()
                        t2[i] += h
                        dJ = (blk.jacobian(t2[sl]) - jacs[b]) / h
                        Hx[sl, i] = np.tensordot(dJ, Gb, axes=([1, 2], [0, 1]))
                return Hx
        return peak_hessian_exact(cl, Dyr, JM, peak.frequency, peak.index, extra)

    def _peak_hessian_fd(self, t, mats, jacs, peak: Peak, rel_step: float, freq_step: float
                         ) -> np.ndarray:
        st = self.structure
        j, w, k = peak.channel, peak.frequency, peak.index
        blocks = set(self.channels[j].assembly.blocks)
        _, g0 = self._fixed_frequency(j, mats, jacs, w, k)
        p = self.n_parameters
        H = np.zeros((p, p))
        for b, sl in enumerate(st.slices):
            if b not in blocks:
                continue
            blk = st.blocks[b]
            for i in range(sl.start, sl.stop):
                h = rel_step * max(1.0, abs(t[i]))
                t2 = t.copy()
                t2[i] += h
                m2, j2 = list(mats), list(jacs)
                m2[b] = blk.matrix(t2[sl])
                j2[b] = blk.jacobian(t2[sl])
                _, g2 = self._fixed_frequency(j, m2, j2, w, k)
                H[:, i] = (g2 - g0) / h
        H = 0.5 * (H + H.T)
        if np.isfinite(w) and w > 0:
            d = freq_step * w
            sp, gp = self._fixed_frequency(j, mats, jacs, w + d, k)
            sm, gm = self._fixed_frequency(j, mats, jacs, w - d, k)
            s0 = float(peak.value)
            phi_ww = (sp - 2.0 * s0 + sm) / d**2
            c = (gp - gm) / (2.0 * d)
            if phi_ww < 0:
                H = H - np.outer(c, c) / phi_ww
        return H

    # ------------------------------------------------------------------ stability
    def stability(self, theta: Sequence[float], *, tol: float = 0.0,
                  gradients: bool = True) -> tuple[float, list[tuple[float, np.ndarray, tuple]]]:
        """Spectral abscissa ``alpha = max_j max Re(eig(A_cl,j))`` and the gradients of the
        real parts of the eigenvalues within ``tol * max(1, |alpha|)`` of it.

        Returns ``(alpha, [(Re lambda, gradient, key), ...])`` with
        ``key = ("eig", channel, lambda, 0)``.
        """
        t, closed, memo = self._closed_all(theta)
        jac = self.structure.block_jacobians(t) if gradients else None
        data = []
        alpha = -np.inf
        for ch, cl in zip(self.channels, closed):
            if cl.A.shape[0] == 0:
                continue
            if not _finite(cl):         # a NaN or an overflow: a failed point, never a result
                return np.inf, []
            if gradients:
                lam, vl, vr = sla.eig(cl.A, left=True, right=True)
            else:
                lam, vl, vr = np.linalg.eigvals(cl.A), None, None
            data.append((ch, cl, lam, vl, vr))
            alpha = max(alpha, float(np.max(lam.real)))
        out: list[tuple[float, np.ndarray, tuple]] = []
        if not gradients or not np.isfinite(alpha):
            return alpha, out
        thr = alpha - tol * max(1.0, abs(alpha))
        for j, (ch, cl, lam, vl, vr) in enumerate(data):
            for i in np.nonzero(lam.real >= thr)[0]:
                if lam[i].imag < 0 and np.any(np.isclose(lam, lam[i].conjugate(), rtol=0,
                                                         atol=CONJUGATE_TOL * (1 + abs(lam[i])))):
                    continue   # the conjugate gives the same real-part gradient
                r, l = vr[:, i], vl[:, i]
                c = np.vdot(l, r)
                if abs(c) < DEFECTIVE_TOL * np.linalg.norm(l) * np.linalg.norm(r):
                    continue   # (nearly) defective eigenvalue: no usable derivative
                p = cl.Br.conj().T @ l / np.conj(c)
                q = cl.Cy @ r
                G = np.real(np.outer(p.conj(), q))
                g = ch.assembly.gradient(G, jac, self.structure.slices, self.n_parameters)
                out.append((float(lam[i].real), g, ("eig", j, complex(lam[i]), 0)))
        return alpha, out

    def describe(self) -> str:
        lines = [f"tuning problem {self.name!r}: plant {self.plant.n_states} states, "
                 f"{self.n_parameters} parameters, {len(self.channels)} channels"]
        for ch in self.channels:
            lines.append(f"  channel {ch.name!r} ({ch.requirement}): {len(ch.plant.w)} -> "
                         f"{len(ch.plant.z)}, {ch.plant.n_states} plant states, blocks "
                         f"{[self.structure.blocks[b].name for b in ch.assembly.blocks]}")
        return "\n".join(lines)
