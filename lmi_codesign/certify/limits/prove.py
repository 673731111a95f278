"""Certified limits of performance: a proven lower bound of gamma for *every* controller.

The argument (docs: "Limits of performance"). Let ``K`` be any internally stabilizing
controller of any order and structure and ``omega`` a frequency where the plant ``P`` is
finite. Where ``K(j omega)`` is finite and the loop is well posed, the closed loop is

.. math::  T(j\\omega) = P_{11} + P_{12}\\, Q\\, P_{21}, \\qquad
           Q = K (I - P_{22} K)^{-1} \\text{ at } j\\omega,

so ``T(j omega)`` lies in the affine set ``{P11 + P12 Q P21 : Q complex}``; elsewhere it is a
limit of such values, and the bounds below pass to the limit (they use exact projectors or
projected duals that depend continuously on ``omega`` where the proof's matrices are
nonsingular). Hence ``||T||_inf >= ||T(j omega)|| >= min_Q ||P11 + P12 Q P21||`` for one
channel, and ``max_j ||T_j||_inf >= min_Q max_j ||P11_j + P12_j Q P21_j||`` for channels
``T_j`` (the ``(z_j, w_j)`` blocks of one closed loop, hence sharing ``P22`` and ``Q``).

* one channel: Parrott's theorem (S. Parrott, "On a quotient norm and the Sz.-Nagy--Foias
  lifting theorem", J. Functional Analysis 30, 1978; C. Davis, W. M. Kahan, H. F.
  Weinberger, "Norm-preserving dilations and their applications to optimal error bounds",
  SIAM J. Numer. Anal. 19(3), 1982) gives the minimum in closed form,
  ``max(||(I - P12 P12^+) P11||, ||P11 (I - P21^+ P21)||)``;
* several channels: the minimum is a convex program whose dual is
  ``max Re sum_j tr(Z_j^H P11_j)`` over ``sum_j ||Z_j||_* <= 1``,
  ``sum_j P12_j^H Z_j P21_j^H = 0`` (weak duality is all the proof needs);
* ``omega = inf`` gives the feedthrough bound on ``D`` (method "feedthrough");
* with integral loops ``y_I -> u_I`` (every admissible controller integrates ``y_I``), the
  steady state has ``y_I = 0`` and the remaining loops have free DC gains: the same bounds on
  the constrained DC plant (method "dc-floor", :mod:`.limits.exact`).

A block ``P12`` (``P21``) whose columns (rows) are dependent at every frequency has no exact
projector; the proof then uses a basis of them whose exact rank :mod:`.rank` decides in
rational arithmetic. The plant is infinite at a pole on the imaginary axis: candidates go
beside such poles (and below the grid for a pole at 0), never on them.

One frequency suffices, so the proof is finite: :mod:`.limits.search` finds candidates in
floating point and :mod:`.limits.exact` proves the best one in ball arithmetic; the certificate
(format ``lmi_codesign.limit-certificate/1``) is issued only after the independent verifier
(:mod:`.limits.verify`) accepts it.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ...errors import (CertificationError, ChannelError, InputFormatError, InternalError,
                       StructureError)
from ...plants import Plant
from ...sizes import MAX_GRID_POINTS
from .. import exact
from .. import format as fmt
from . import exact as lx
from . import rank as lr
from . import search as ls
from ..tolerances import RANK_RTOL
from ..verify_data import plant_digest
from .verify import assumption_text, verify_limit_document

__all__ = ["LimitOptions", "PerformanceLimit", "performance_limit", "plant_channels",
           "encode_merge", "LIMIT_FORMAT"]

log = logging.getLogger(__name__)
LIMIT_FORMAT = lx.LIMIT_FORMAT
_KEYS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


@dataclass(frozen=True)
class LimitOptions:
    """Options of :func:`performance_limit` (every budget is a count, never a time).

    Parameters
    ----------
    grid_points : int
        Log-spaced frequencies of the search grid [120], plus the plant's lightly damped pole
        and zero frequencies.
    frequency_range : (float, float), optional
        Grid span in rad/s [from the plant's eigenvalues: ``|lambda|_min / 20`` to
        ``20 |lambda|_max``].
    refine_points : int
        Local maxima of the grid refined by golden-section search [3].
    refine_steps : int
        Evaluations per refinement [30].
    max_convex_solves : int
        Budget of dual convex programs for several channels [24].
    max_proof_attempts : int
        Candidates tried in ball arithmetic, best first, before giving up [6].
    precision : int
        Ball precision in bits [128] (each proof is retried once at twice this).
    include_dc, include_infinity : bool
        Add ``omega = 0`` (when the plant is finite there) and the feedthrough [True].
    dc_floor : bool
        Use the integral loops, when given, for a DC floor candidate [True].
    frequencies : bool
        Search finite frequencies [True] (False: only the feedthrough / DC floor).
    rank_rtol : float
        Relative rank tolerance of the float search
        [:data:`~lmi_codesign.certify.tolerances.RANK_RTOL`] (the proof never uses it).
    """

    grid_points: int = 120
    frequency_range: tuple[float, float] | None = None
    refine_points: int = 3
    refine_steps: int = 30
    max_convex_solves: int = 24
    max_proof_attempts: int = 6
    precision: int = exact.DEFAULT_PREC
    include_dc: bool = True
    include_infinity: bool = True
    dc_floor: bool = True
    frequencies: bool = True
    rank_rtol: float = RANK_RTOL

    def __post_init__(self) -> None:
        for name in ("grid_points", "refine_points", "refine_steps", "max_convex_solves",
                     "max_proof_attempts", "precision"):
            v = getattr(self, name)
            low = 2 if name == "grid_points" else (53 if name == "precision" else 0)
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise InputFormatError(f"LimitOptions: {name} must be an integer >= {low}, "
                                       f"found {v!r}")
        if self.grid_points > MAX_GRID_POINTS:
            raise InputFormatError(f"LimitOptions: grid_points must be at most "
                                   f"{MAX_GRID_POINTS}, found {self.grid_points}")
        if self.max_proof_attempts < 1:
            raise InputFormatError("LimitOptions: max_proof_attempts must be >= 1, found "
                                   f"{self.max_proof_attempts}")
        if self.frequency_range is not None:
            lo, hi = (float(x) for x in self.frequency_range)
            if not (0 < lo < hi < math.inf):
                raise InputFormatError(f"LimitOptions: frequency_range must be 0 < low < high "
                                       f"< inf, found {self.frequency_range!r}")
            object.__setattr__(self, "frequency_range", (lo, hi))
        if not (0 < self.rank_rtol < 1):
            raise InputFormatError(f"LimitOptions: rank_rtol must be in (0, 1), found "
                                   f"{self.rank_rtol!r}")


@dataclass(frozen=True, eq=False)
class PerformanceLimit:
    """A proven lower bound of ``max_j ||T_j||_inf`` over a class of controllers.

    Attributes
    ----------
    gamma_lo_any_controller : float
        The proven bound (0.0 when nothing was proven).
    frequency : float or None
        Where it was proven (rad/s; ``inf`` for the feedthrough, 0 for a DC floor).
    method : str or None
        "parrott", "dual", "feedthrough" or "dc-floor".
    channels : tuple of str
    per_channel : tuple of float
        Float estimates of each channel's own Parrott value at that frequency (informational).
    certified : bool
        The certificate was built and accepted by the independent verifier.
    reason : str
    assumption : str
        The controllers the bound holds for.
    estimate : float
        The best floating-point candidate found by the search (not proven).
    time_s, cpu_s : float
        Wall-clock and CPU seconds.
    certificate : dict or None
        The sealed ``lmi_codesign.limit-certificate/1`` document.
    candidates : tuple of (str, float, float)
        ``(method, frequency, float value)`` of the candidates tried, best first.
    plant : Plant or None
        The plant the bound is about (its identity is the certificate's
        ``claims.plant_digest``).
    """

    gamma_lo_any_controller: float
    frequency: float | None
    method: str | None
    channels: tuple[str, ...]
    per_channel: tuple[float, ...]
    certified: bool
    reason: str
    assumption: str
    estimate: float = 0.0
    time_s: float = 0.0
    cpu_s: float = 0.0
    certificate: dict | None = field(default=None, repr=False)
    candidates: tuple[tuple[str, float, float], ...] = ()
    plant: Plant | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        g = self.gamma_lo_any_controller
        if not (math.isfinite(g) and g >= 0):
            raise InternalError(f"PerformanceLimit: expected a finite bound >= 0, found {g!r}")
        if self.certified and (self.certificate is None or g <= 0):
            raise InternalError("PerformanceLimit: a certified limit needs its certificate and a "
                                "positive bound")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the CLI's ``--json`` keys, without the certificate body)."""
        f = self.frequency
        return {"gamma_lo_any_controller": self.gamma_lo_any_controller,
                "frequency": None if f is None else ("inf" if math.isinf(f) else f),
                "method": self.method, "certified": self.certified, "reason": self.reason,
                "channels": list(self.channels), "per_channel": list(self.per_channel),
                "assumption": self.assumption, "estimate": self.estimate,
                "time_s": self.time_s, "cpu_s": self.cpu_s}

    def write(self, path: str | Path) -> None:
        """Write the certificate (raises :class:`~lmi_codesign.errors.CertificationError` when
        there is none: the limit was not proven)."""
        if self.certificate is None:
            raise CertificationError(f"no certificate to write: {self.reason}")
        Path(path).write_text(json.dumps(self.certificate, indent=1, sort_keys=True) + "\n")


# ---------------------------------------------------------------------- channels
def plant_channels(plant: Plant, channels: Any = None
                   ) -> list[tuple[str, tuple[int, ...], tuple[int, ...]]]:
    """Resolve a channel map to ``(name, z indices, w indices)``.

    ``channels``: None (one channel, every ``w -> z``), a mapping ``name -> (z names, w
    names)``, or a sequence of ``(name, z names, w names)``. Raises ``ChannelError`` for unknown
    or empty signal lists and duplicate names.
    """
    if channels is None:
        return [("all", tuple(range(len(plant.z))), tuple(range(len(plant.w))))]
    items = list(channels.items()) if isinstance(channels, Mapping) else list(channels)
    out = []
    for it in items:
        if isinstance(channels, Mapping):
            name, (zs, ws) = it
        else:
            try:
                name, zs, ws = it
            except (TypeError, ValueError) as exc:
                raise ChannelError(f"channel {it!r}: expected (name, z names, w names)") from exc
        zs = [zs] if isinstance(zs, str) else list(zs)
        ws = [ws] if isinstance(ws, str) else list(ws)
        bad_z = [s for s in zs if s not in plant.z]
        bad_w = [s for s in ws if s not in plant.w]
        if bad_z or bad_w or not zs or not ws:
            raise ChannelError(f"channel {name!r}: expected non-empty lists of performance "
                               f"outputs among z = {list(plant.z)} and disturbances among w = "
                               f"{list(plant.w)}; unknown z {bad_z}, unknown w {bad_w}")
        out.append((str(name), tuple(plant.z.index(s) for s in zs),
                    tuple(plant.w.index(s) for s in ws)))
    names = [c[0] for c in out]
    if not out or len(set(names)) != len(names):
        raise ChannelError(f"channels: expected at least one channel with distinct names, found "
                           f"{names}")
    return out


# ---------------------------------------------------------------------- search
def _merges(data, integral) -> dict[str, lx.Merge | None]:
    """The exact control / measurement bases of each kind of point, computed once."""
    return {"finite": lx.control_merge(data, 1.0), "inf": lx.control_merge(data, math.inf),
            "dc": lx.control_merge(data, 0.0, integral) if integral is not None else None}


def _evaluate(data, omega, chans, opts, integral=None, merges=None, poles=()
              ) -> tuple[float, list, Any]:
    """``(value, options per channel, point)`` of the float search at one point; a point
    numerically on an axis pole has no value (the float plant there is rounding noise)."""
    mg = None
    if merges is not None:
        mg = merges["dc" if integral is not None else
                    "inf" if math.isinf(omega) else "finite"]
    if integral is None and math.isfinite(omega) and ls.on_pole(poles, omega):
        return 0.0, [], None
    pt = ls.float_point(data, omega, integral, mg)
    if pt is None:
        return 0.0, [], None
    per = [ls.parrott_options(pt, z, w, opts.rank_rtol) for _, z, w in chans]
    return max((p[0][0] if p else 0.0) for p in per), per, pt


def _candidates(data, chans, opts: LimitOptions, integral) -> list[ls.Candidate]:
    cands: list[ls.Candidate] = []
    multi = len(chans) > 1
    solves = [0]
    merges = _merges(data, integral)
    poles = ls.axis_poles(data["A"])

    def ev(omega, integ=None):
        return _evaluate(data, omega, chans, opts, integ, merges, poles)

    def parrott_cands(omega, per, dc=False):
        values = tuple((p[0][0] if p else 0.0) for p in per)
        for k, options in enumerate(per):
            for v, side, vec, basis in options:
                cands.append(ls.Candidate(v, omega, "parrott", dc, k, side, vec,
                                          per_channel=values, basis=basis))

    def dual_cand(omega, pt, per, dc=False):
        if not multi or pt is None or solves[0] >= opts.max_convex_solves:
            return 0.0
        solves[0] += 1
        # with disturbances merged along common exact directions (E), the merged constraint
        # is equivalent to the original one when the directions are at most as many as the
        # measurements (and stronger otherwise), and its projection system keeps the exact
        # structure of the channels (the plain one can be nearly singular: ELMO's hub
        # perturbation reaches the misalignment 1e-12 times less than the hub angle, so its
        # direction and the angle-noise direction are almost parallel); both are candidates
        best = 0.0
        for merged in ((True, False) if pt.E is not None and pt.E.shape[0] > 0 else (False,)):
            res = ls.dual_float(pt, [(z, w) for _, z, w in chans], merged)
            if res is None:
                continue
            cands.append(ls.Candidate(res[0], omega, "dual", dc, Z=res[1], merged=merged,
                                      per_channel=tuple((p[0][0] if p else 0.0) for p in per)))
            best = max(best, res[0])
        # numerically dependent columns of P12 or rows of P21 (over all channels) make the
        # proof's projection singular: the same program on bases of them, whose exact rank
        # the proof checks (limits.rank); at most one per counted solve, and not counted, so
        # that the budget of the search before the bases existed is unchanged
        bases = ls.dual_bases(pt, [(z, w) for _, z, w in chans], opts.rank_rtol)
        if bases is not None and not dc and math.isfinite(omega):
            res = ls.dual_float(pt, [(z, w) for _, z, w in chans], False, bases)
            if res is not None:
                cands.append(ls.Candidate(res[0], omega, "dual", Z=res[1], dual_basis=bases,
                                          per_channel=tuple((p[0][0] if p else 0.0)
                                                            for p in per)))
                best = max(best, res[0])
        return best

    points, beside = ls.search_points(ev, data, opts, poles, multi)
    seen: set[float] = set()

    def visit(omegas):
        for omega in omegas:
            if omega in seen:
                continue
            seen.add(omega)
            _, per, pt = ev(omega)
            parrott_cands(omega, per)
            dual_cand(omega, pt, per)

    visit(points)
    if multi and opts.frequencies:   # refine the joint value around its best finite point
        duals = [c for c in cands if c.kind == "dual" and 0 < c.frequency < math.inf]
        if duals and solves[0] < opts.max_convex_solves:
            c0 = max(duals, key=lambda c: c.value)

            def joint(w):
                _, per, pt = ev(w)
                return dual_cand(w, pt, per)
            steps = min(opts.max_convex_solves - solves[0], opts.refine_steps)
            if steps >= 2:
                ls.golden_refine(joint, c0.frequency / 1.5, c0.frequency * 1.5, steps)
    if integral is not None and opts.dc_floor:
        _, per, pt = ev(0.0, integral)
        parrott_cands(0.0, per, dc=True)
        dual_cand(0.0, pt, per, dc=True)
    visit(beside)
    cands.sort(key=lambda c: -c.value)
    return cands


# ---------------------------------------------------------------------- proof and document
def _cvec(v: np.ndarray) -> dict[str, list[str]]:
    v = np.asarray(v, dtype=complex).reshape(-1)
    return {"real": fmt.encode_vector(v.real), "imag": fmt.encode_vector(v.imag)}


def _cmat(M: np.ndarray) -> dict[str, Any]:
    M = np.asarray(M, dtype=complex)
    return {"real": fmt.encode_matrix(M.real), "imag": fmt.encode_matrix(M.imag)}


def _prove(data, chans, c: ls.Candidate, integral, prec: int) -> float | None:
    """The largest float certainly below the candidate's ball bound (None if not proven)."""
    for bits in (prec, 2 * prec):
        with exact.working_precision(bits):
            try:
                pt = lx.plant_point(data, c.frequency, integral if c.dc_floor else None)
                if c.kind == "parrott":
                    _, z, w = chans[c.channel]
                    if c.basis is not None:
                        problem = (lr.check_side_basis(data, c.frequency, c.side, z, w,
                                                       pt.u_kept, pt.y_kept, _basis(pt, c))
                                   if not c.dc_floor else "no basis at the DC floor")
                        if problem:
                            log.debug("basis at %r refused: %s", c.frequency, problem)
                            return None
                    ball = lx.parrott_bound(pt, z, w, c.side, c.vector, c.basis)
                else:
                    if c.dual_basis is not None:
                        problem = lr.check_dual_basis(
                            data, c.frequency, [(z, w) for _, z, w in chans], pt.u_kept,
                            pt.y_kept, *_dual_signals(pt.u_kept, pt.y_kept, c))
                        if problem:
                            log.debug("bases at %r refused: %s", c.frequency, problem)
                            return None
                        pt = lx.restrict(pt, *c.dual_basis)
                    ball = lx.dual_bound(pt, [(z, w) for _, z, w in chans], c.Z, c.merged)
            except lx.PointError as exc:
                log.debug("proof at %r failed: %s", c.frequency, exc)
                continue
            if ball.lower() > 0:
                return exact.float_below(ball)
    return None


def _basis(pt: lx.Point | lx.Merge, c: ls.Candidate) -> list[int]:
    """The plant indices of the candidate's basis (kept controls or measurements)."""
    kept = pt.u_kept if isinstance(pt, lx.Point) else pt.u_basis
    if c.side != "left":
        kept = pt.y_kept if isinstance(pt, lx.Point) else pt.y_basis
    return [kept[i] for i in (c.basis or ())]


def _dual_signals(u_kept, y_kept, c: ls.Candidate) -> tuple[list[int] | None, list[int] | None]:
    """The plant indices of a dual candidate's bases (None: the whole block)."""
    ub, yb = c.dual_basis or (None, None)
    return (None if ub is None else [u_kept[i] for i in ub],
            None if yb is None else [y_kept[i] for i in yb])


def _method(c: ls.Candidate) -> str:
    if c.dc_floor:
        return "dc-floor"
    if math.isinf(c.frequency):
        return "feedthrough"
    return c.kind


def encode_merge(mg: lx.Merge) -> dict[str, Any]:
    """The ``proof.merge`` member: the exact control / measurement bases of the proof."""
    return {"u": list(mg.u_basis), "u_coef": fmt.encode_rational_matrix(mg.u_coef),
            "y": list(mg.y_basis), "y_coef": fmt.encode_rational_matrix(mg.y_coef)}


def _document(plant: Plant, data, chans, loops, integral, c: ls.Candidate, gamma: float,
              metadata: dict) -> dict:
    proof: dict[str, Any]
    if c.kind == "parrott":
        proof = {"kind": "parrott", "channel": c.channel, "side": c.side,
                 "vector": _cvec(c.vector)}
    else:
        proof = {"kind": "dual", "merged": c.merged, "Z": [_cmat(Z) for Z in c.Z]}
    use_loops = loops if c.dc_floor else []
    mg = lx.control_merge(data, c.frequency, integral if c.dc_floor else None)
    if c.kind == "parrott" and c.basis is not None:
        proof["basis"] = _basis(mg, c)
    if c.kind == "dual" and c.dual_basis is not None:
        ub, yb = _dual_signals(mg.u_basis, mg.y_basis, c)
        proof["basis"] = {"u": ub, "y": yb}
    proof["merge"] = encode_merge(mg)
    names = {"w": list(plant.w), "u": list(plant.u), "z": list(plant.z), "y": list(plant.y)}
    doc = {
        "format": LIMIT_FORMAT,
        "claims": {"certified": True, "gamma_lo_any_controller": fmt.encode_float(gamma),
                   "gamma_lo_decimal": gamma, "frequency": fmt.encode_float(c.frequency),
                   "method": _method(c), "channels": [n for n, _, _ in chans],
                   "assumption": assumption_text(use_loops),
                   "plant_digest": plant_digest({**data, **names})},
        "plant": {**{k: fmt.encode_matrix(data[k]) for k in _KEYS}, **names,
                  "name": plant.name},
        "channels": [{"name": n, "z": list(z), "w": list(w)} for n, z, w in chans],
        "integral_loops": [{"y": y, "u": u} for y, u in use_loops],
        "proof": proof,
        "metadata": metadata,
    }
    return fmt.seal(doc)


def _checked_plant(plant: Plant, channels: Any,
                   integral_loops: Sequence[tuple[str, str]] | None):
    """``(chans, loops, integral, data)`` of :func:`performance_limit`'s checked arguments.

    ``integral`` holds the loops' measurement and control indices (None without loops),
    ``data`` the plant's blocks as float arrays.
    """
    if not isinstance(plant, Plant):
        raise StructureError(f"performance_limit: expected a Plant, found "
                             f"{type(plant).__name__}")
    if plant.w_delta or plant.z_delta:
        raise StructureError(f"performance_limit: plant {plant.name!r} has open parameter "
                             f"channels {list(plant.w_delta)}; close them first "
                             "(Plant.with_parameters)")
    chans = plant_channels(plant, channels)
    loops = [(str(y), str(u)) for y, u in (integral_loops or ())]
    for y, u in loops:
        if y not in plant.y or u not in plant.u:
            raise ChannelError(f"integral loop {y!r} -> {u!r}: expected a measurement among "
                               f"{list(plant.y)} and a control among {list(plant.u)}")
    integral = None
    if loops:
        integral = ([plant.y.index(y) for y, _ in loops], [plant.u.index(u) for _, u in loops])
    data = {k: np.array(getattr(plant, k), dtype=float) for k in _KEYS}
    for k in _KEYS:
        if not np.all(np.isfinite(data[k])):
            raise StructureError(f"performance_limit: plant {plant.name!r} block {k} has "
                                 "non-finite entries")
    return chans, loops, integral, data


def performance_limit(plant: Plant, channels: Any = None, options: LimitOptions | None = None,
                      *, integral_loops: Sequence[tuple[str, str]] | None = None
                      ) -> PerformanceLimit:
    """Prove a lower bound of ``max_j ||T_j||_inf`` for every stabilizing controller.

    Parameters
    ----------
    plant : Plant
        Standard-form plant (its ``u``/``y`` are the controller's signals); plant parameter
        channels must be closed (:meth:`Plant.with_parameters`).
    channels : optional
        Channel map (:func:`plant_channels`); default one channel ``w -> z``.
    options : LimitOptions, optional
    integral_loops : sequence of (y name, u name), optional
        Loops on which every admissible controller integrates the measurement; adds the DC
        floor (whose bound then holds only for such controllers: ``assumption`` says so).

    Returns
    -------
    PerformanceLimit
        ``certified`` is True only when the certificate passed the independent verifier.

    Raises
    ------
    ChannelError, StructureError
        Bad channel map, unknown loop signals, or open plant parameter channels.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    opts = options or LimitOptions()
    chans, loops, integral, data = _checked_plant(plant, channels, integral_loops)
    names = tuple(n for n, _, _ in chans)
    cands = _candidates(data, chans, opts, integral)
    tried = tuple((_method(c), c.frequency, c.value) for c in cands[:opts.max_proof_attempts])
    estimate = cands[0].value if cands else 0.0

    def done(**kw) -> PerformanceLimit:
        return PerformanceLimit(channels=names, estimate=estimate, candidates=tried,
                                time_s=time.perf_counter() - t0,
                                cpu_s=time.process_time() - c0, **kw)

    if not cands:
        return done(gamma_lo_any_controller=0.0, frequency=None, method=None, per_channel=(),
                    certified=False, reason="no positive candidate: every point searched gives "
                    "a zero bound", assumption=assumption_text([]))
    why = []
    proven: list[tuple[float, ls.Candidate]] = []
    for c in cands[:opts.max_proof_attempts]:
        # a candidate proven below its float value (beside a pole the float plant is less
        # accurate) does not end the search: the next ones are tried while their float value
        # could beat it, and the best proven one is kept
        if proven and c.value <= max(g for g, _ in proven):
            break
        gamma = _prove(data, chans, c, integral, opts.precision)
        if gamma is None:
            why.append(f"{_method(c)} at {c.frequency:g}: not proven")
            continue
        proven.append((gamma, c))
    for gamma, c in sorted(proven, key=lambda t: -t[0]):
        meta = {"note": "outside the claims", "estimate": c.value,
                "per_channel_parrott": list(c.per_channel), "search_candidates": len(cands),
                "options": {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in opts.__dict__.items()}}
        doc = _document(plant, data, chans, loops, integral, c, gamma, meta)
        report = verify_limit_document(doc, prec=opts.precision)
        if not report.verified:
            why.append(f"{_method(c)} at {c.frequency:g}: verifier rejected ({report.reason})")
            continue
        use = loops if c.dc_floor else []
        return done(gamma_lo_any_controller=gamma, frequency=c.frequency, method=_method(c),
                    per_channel=c.per_channel, certified=True,
                    reason=f"proven and verified ({report.reason})",
                    assumption=assumption_text(use), certificate=doc, plant=plant)
    return done(gamma_lo_any_controller=0.0, frequency=None, method=None, per_channel=(),
                certified=False, reason="; ".join(why), assumption=assumption_text([]))
