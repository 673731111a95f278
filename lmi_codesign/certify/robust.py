"""Certified gamma bounds over a plant-parameter interval (robust bounded-real covering).

A design tuned at one payload mass must hold for the others: this module proves, for a plant
in LFR form with one real parameter ``delta`` (value ``nominal + scale delta``) and a fixed
controller, that **for every parameter value in an interval** the closed loop is stable and
each channel's norm is ``<= gamma_hi``, and that ``gamma_lo <= sup_delta ||T(delta)||_inf``.

Method (a verified covering by robust bounded-real conditions):

1. the interval is covered by pieces ``[c - r, c + r]``; on each piece a diagonal D-scaling
   ``T`` and a level ``gamma`` are chosen (floating point: frequency-grid search for ``T``,
   then a bisection on ``gamma`` with :func:`lmi_codesign.norms.hinf_norm`) so that the scaled,
   re-centred loop of :func:`.robust_exact.scaled_system` has norm ``< 1``;
2. that *exact* rational system is certified with :func:`.bounds.certify_exact` (Riccati
   candidate ``P``, proof in ball arithmetic); its bound ``<= 1`` proves ``gamma`` on the whole
   piece (theorem in :mod:`.robust_exact`);
3. a piece whose bound is much above the sampled nominal norms (D-scaling conservatism grows
   with the width) is split in two, up to ``max_pieces``;
4. lower bound: the closed loop at sample parameter values (piece ends and centres) is formed
   exactly and ``||T(j omega) v|| / ||v||`` enclosed in ball arithmetic
   (:func:`.exact.gain_lower_bound`).

Soundness rests on the verified inequalities only; every floating-point step above just picks
candidates. The file written by :class:`RobustCertificate` is re-checked by
:mod:`.verify_robust`, which re-derives the loop from the plant and controller data.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import CertificationError, ChannelError, StructureError
from ..plants import Plant
from ..systems import System
from . import exact
from . import format as fmt
from . import robust_exact as rx
from .bounds import CertifyOptions, certify_exact
from .robust_search import (NominalNorms, best_scaling, closed_scaled_response, level_for,
                            recentred_float)

__all__ = ["RobustOptions", "RobustPiece", "LowerSample", "RobustChannel", "RobustCertificate",
           "certify_robust", "lfr_blocks", "ROBUST_FORMAT"]

log = logging.getLogger(__name__)

#: Format identifier of robust certificate files.
ROBUST_FORMAT = fmt.ROBUST_FORMAT


@dataclass(frozen=True)
class RobustOptions:
    """Options of the robust covering.

    Parameters
    ----------
    max_pieces : int
        The narrowest piece is ``1 / max_pieces`` of the interval [256].
    split_tol : float
        A piece is split while its (grid) robust bound exceeds the largest sampled nominal norm
        on it by more than this fraction [0.02].
    grid : int
        Log-spaced frequencies of the scaling search, besides the closed-loop pole
        frequencies [300].
    certify_rtol : float
        Target tightness of each piece's certificate [1e-6].
    time_limit : float or None
        Seconds per channel (search + proofs) [300]; pieces left when it runs out are reported
        as not certified.
    """

    max_pieces: int = 256
    split_tol: float = 0.02
    grid: int = 300
    certify_rtol: float = 1e-6
    time_limit: float | None = 300.0

    def __post_init__(self) -> None:
        if isinstance(self.max_pieces, bool) or int(self.max_pieces) != self.max_pieces \
                or self.max_pieces < 1:
            raise StructureError(f"robust options: max_pieces must be an integer >= 1, found "
                                 f"{self.max_pieces!r}")
        if isinstance(self.grid, bool) or int(self.grid) != self.grid or self.grid < 10:
            raise StructureError(f"robust options: grid must be an integer >= 10, found "
                                 f"{self.grid!r}")
        for name in ("split_tol", "certify_rtol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise StructureError(f"robust options: {name} must be positive, found {v!r}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise StructureError(f"robust options: time_limit must be positive or None, found "
                                 f"{self.time_limit!r}")


@dataclass(frozen=True, eq=False)
class RobustPiece:
    """One piece ``[lo, hi]`` (normalized ``delta``) of the covering.

    ``gamma`` is the proven bound on the piece (None when not certified); ``P_terms`` prove it
    (``P = sum(P_terms)`` exactly, for :func:`.robust_exact.scaled_system` at level 1), with
    ``congruence`` the optional hint of the definiteness tests (:func:`.exact.brl_holds`).
    """

    lo: float
    hi: float
    scaling: tuple[float, ...]
    gamma: float | None
    certified: bool
    reason: str
    gamma_estimate: float = math.nan
    P_terms: tuple = ()
    time_s: float = 0.0
    congruence: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        return {"delta_lo": self.lo, "delta_hi": self.hi, "scaling": list(self.scaling),
                "gamma": self.gamma, "certified": self.certified, "reason": self.reason,
                "gamma_estimate": None if math.isnan(self.gamma_estimate) else
                self.gamma_estimate, "time_s": self.time_s}


@dataclass(frozen=True, eq=False)
class LowerSample:
    """A proven ``gamma_lo <= ||T(delta)||_inf`` at one parameter value."""

    delta: float
    gamma_lo: float
    omega: float
    v: np.ndarray


@dataclass(frozen=True, eq=False)
class RobustChannel:
    """The robust bound of one channel over the parameter interval.

    Attributes
    ----------
    name : str
    lo, hi : float
        The interval of normalized ``delta`` covered.
    pieces : tuple of RobustPiece
    samples : tuple of LowerSample
    gamma_lo : float or None
        Proven lower bound of ``sup_delta ||T(delta)||_inf`` (max of the samples).
    gamma_hi : float or None
        Proven bound for every ``delta`` in ``[lo, hi]`` (None unless all pieces certified).
    plant : dict
        The LFR plant blocks (first ``k`` ``w``/``z`` are the parameter channel).
    k : int
        Size of the parameter channel (``delta`` repeated ``k`` times).
    """

    name: str
    lo: float
    hi: float
    pieces: tuple
    samples: tuple
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    reason: str
    time_s: float
    plant: dict = field(repr=False, default_factory=dict)
    k: int = 1

    def to_dict(self) -> dict:
        return {"name": self.name, "delta_lo": self.lo, "delta_hi": self.hi,
                "gamma_lo": self.gamma_lo, "gamma_hi": self.gamma_hi,
                "certified": self.certified, "reason": self.reason, "time_s": self.time_s,
                "pieces": [p.to_dict() for p in self.pieces]}


# ---------------------------------------------------------------------- LFR plant data
def lfr_blocks(plant: Plant, parameter: str) -> tuple[dict[str, Any], int]:
    """HIFOO blocks of ``plant`` with the parameter channel first in ``w`` and ``z``.

    Returns ``(blocks, k)``. The plant must have exactly this one parameter (close the others
    with :meth:`~lmi_codesign.plants.Plant.with_parameters` first).
    """
    names = [p.name for p in plant.parameters]
    if names != [parameter]:
        raise ChannelError(f"robust certificate: plant {plant.name!r} must have exactly the "
                           f"parameter {parameter!r} open, found parameters {names}")
    p = plant.parameter(parameter)
    sys = plant.system
    w = list(p.inputs) + list(plant.w)
    z = list(p.outputs) + list(plant.z)
    ii = sys.input_index(w)
    iu = sys.input_index(list(plant.u))
    oz = sys.output_index(z)
    oy = sys.output_index(list(plant.y))
    B, C, D = sys.B, sys.C, sys.D
    blocks = {"A": np.array(sys.A), "B1": B[:, ii], "B2": B[:, iu], "C1": C[oz], "C2": C[oy],
              "D11": D[np.ix_(oz, ii)], "D12": D[np.ix_(oz, iu)], "D21": D[np.ix_(oy, ii)],
              "D22": D[np.ix_(oy, iu)], "w": tuple(w), "u": tuple(plant.u), "z": tuple(z),
              "y": tuple(plant.y), "name": plant.name}
    return blocks, len(p.inputs)


# ---------------------------------------------------------------------- one channel
def _robust_channel(name: str, M: tuple, Mf: tuple[np.ndarray, ...], k: int, lo: float,
                    hi: float, opts: RobustOptions, say: Callable[[str], None],
                    blocks: dict, level: float, nominal: NominalNorms) -> RobustChannel:
    """Covering of ``[lo, hi]`` for one channel, refined left to right (depth first).

    A piece is split in two when no D-scaling makes its parameter loop small on the frequency
    grid, when its grid bound exceeds the sampled nominal norms by more than ``split_tol``, or
    when its proof fails -- as long as the halves are at least ``(hi - lo) / max_pieces`` wide.
    A piece whose bound is ``<= level`` is never split for tightness (several channels: only
    the largest bound matters).
    """
    t0 = time.monotonic()
    deadline = None if opts.time_limit is None else t0 + opts.time_limit
    samples_f = nominal.samples
    min_width = (hi - lo) / opts.max_pieces

    stack = [(lo, hi)]
    pieces: list[RobustPiece] = []
    t_prev = None
    while stack:
        a, b = stack.pop(0)
        c, r = 0.5 * (a + b), 0.5 * (b - a)
        can_split = 0.5 * (b - a) >= min_width * (1 - 1e-12)
        if deadline is not None and time.monotonic() > deadline:
            pieces.append(RobustPiece(a, b, (), None, False, "time limit reached"))
            continue
        parts = recentred_float(Mf, k, c)
        if float(np.max(np.linalg.eigvals(parts[0]).real, initial=-math.inf)) >= 0:
            if can_split:
                stack[:0] = [(a, c), (c, b)]
                continue
            pieces.append(RobustPiece(a, b, (), None, False, "closed loop unstable at the "
                                                              "piece centre"))
            continue
        H = closed_scaled_response(parts, opts.grid)
        ref = max(nominal(a), nominal(c), nominal(b))
        t, g = best_scaling(H, k, r, t_prev)
        if not math.isfinite(g) and t_prev is not None:
            t, g = best_scaling(H, k, r, None)
        loose = g > max((1.0 + opts.split_tol) * ref, level)
        if can_split and (not math.isfinite(g) or loose):
            stack[:0] = [(a, c), (c, b)]
            continue
        piece = _certify_piece(M, k, a, b, parts, t, g, opts, deadline)
        if not piece.certified and can_split and "time limit" not in piece.reason:
            stack[:0] = [(a, c), (c, b)]
            continue
        pieces.append(piece)
        if piece.certified:
            t_prev = np.asarray(piece.scaling)
        say(f"    {name}: delta in [{a:+.5f}, {b:+.5f}] -> gamma <= {piece.gamma} "
            f"({piece.reason})")
    samples = []
    finite = [(v[0], d) for d, v in samples_f.items() if math.isfinite(v[0]) and np.any(v[2])]
    if finite:
        # one proven lower bound: at the sampled parameter value with the largest norm
        _, d = max(finite)
        val, w, v = samples_f[d]
        ball = exact.gain_lower_bound(*rx.closed_at(M, k, d), w, v)
        samples.append(LowerSample(d, exact.float_below(ball), w, v))
    ok = bool(pieces) and all(p.certified for p in pieces)
    g_hi = max(p.gamma for p in pieces) if ok else None
    g_lo = max((s.gamma_lo for s in samples), default=None)
    if g_lo is not None and g_hi is not None and g_lo > g_hi:
        raise CertificationError(f"robust certificate {name}: proven lower bound {g_lo} above "
                                 f"the proven upper bound {g_hi} (internal error)")
    bad = [p for p in pieces if not p.certified]
    reason = (f"certified on {len(pieces)} pieces" if ok else
              f"{len(bad)} of {len(pieces)} pieces not certified, first "
              f"[{bad[0].lo:+.5f}, {bad[0].hi:+.5f}]: {bad[0].reason}")
    return RobustChannel(name, lo, hi, tuple(pieces), tuple(samples), g_lo, g_hi, ok, reason,
                         time.monotonic() - t0, blocks, k)


def _certify_piece(M, k, a, b, parts, t, g_grid, opts, deadline) -> RobustPiece:
    """Level and proof of one piece (its centre loop is stable: the covering checked it)."""
    ts = time.monotonic()
    r = 0.5 * (b - a)

    def done(gamma, ok, reason, terms=(), est=math.nan, hint=None):
        return RobustPiece(a, b, tuple(float(x) for x in t), gamma, ok, reason, est,
                           tuple(terms), time.monotonic() - ts, hint)

    if deadline is not None and time.monotonic() > deadline:
        return done(None, False, "time limit reached before this piece")
    if not math.isfinite(g_grid):
        return done(None, False, "no D-scaling makes the parameter loop small on this piece "
                                 "(robust stability not shown)")
    gamma = level_for(parts, r, t, g_grid, deadline=deadline)
    if gamma is None:
        return done(None, False, "time limit reached while choosing this piece's level")
    if not math.isfinite(gamma):
        return done(None, False, "robust stability not shown (scaled norm stays >= 1)")
    # only "scaled norm <= 1" matters (gamma is set above), not the tightness of that bound
    copts = CertifyOptions(target_rtol=max(opts.certify_rtol, 1e-3),
                           time_limit=None if deadline is None
                           else max(deadline - time.monotonic(), 1.0))
    last = "not attempted"
    for bump in (1e-5, 1e-4, 1e-3):
        g_try = float(np.nextafter(gamma * (1.0 + bump), math.inf))
        data = rx.scaled_system(M, k, a, b, t, g_try)
        approx = System(*(exact.fmpq_to_float(X) for X in data))
        bound = certify_exact(data, approx, copts)
        if bound.certified and bound.gamma_hi is not None and bound.gamma_hi <= 1.0:
            return done(g_try, True, f"proven (scaled norm <= {bound.gamma_hi:.9f})",
                        bound.P_terms, gamma, getattr(bound, "congruence", None))
        last = (bound.reason if not bound.certified else
                f"scaled norm bound {bound.gamma_hi:.9f} > 1")
        if deadline is not None and time.monotonic() > deadline:
            break
    return done(None, False, f"not proven: {last}", (), gamma)


# ---------------------------------------------------------------------- public API
@dataclass(frozen=True, eq=False)
class RobustCertificate:
    """Robust certified bounds of several channels over one parameter interval.

    ``gamma_hi`` bounds every channel at every parameter value of ``[value_lo, value_hi]``;
    ``gamma_lo`` is a proven lower bound of the worst channel's norm over the interval.
    """

    parameter: dict
    channels: tuple
    controller: dict
    name: str = ""
    metadata: dict = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        return bool(self.channels) and all(c.certified for c in self.channels)

    @property
    def gamma_hi(self) -> float | None:
        return max(c.gamma_hi for c in self.channels) if self.certified else None

    @property
    def gamma_lo(self) -> float | None:
        los = [c.gamma_lo for c in self.channels if c.gamma_lo is not None]
        return max(los) if los else None

    @property
    def value_range(self) -> tuple[float, float]:
        p = self.parameter
        lo = min(c.lo for c in self.channels)
        hi = max(c.hi for c in self.channels)
        return p["nominal"] + p["scale"] * lo, p["nominal"] + p["scale"] * hi

    def to_dict(self) -> dict[str, Any]:
        """The sealed certificate document (raises if a channel is not certified)."""
        if not self.certified:
            bad = [c.name for c in self.channels if not c.certified]
            raise CertificationError(f"robust certificate {self.name!r}: channels {bad} not "
                                     "certified; no certificate can be written")
        chans = []
        for c in self.channels:
            pb = c.plant
            plant = {x: fmt.encode_matrix(pb[x]) for x in
                     ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")}
            plant.update({x: list(pb[x]) for x in ("w", "u", "z", "y")})
            plant["name"] = str(pb.get("name", ""))
            chans.append({
                "name": c.name, "plant": plant, "parameter_channels": c.k,
                "gamma_hi": fmt.encode_float(c.gamma_hi),
                "gamma_lo": fmt.encode_float(c.gamma_lo if c.gamma_lo is not None else 0.0),
                "pieces": [{"delta_lo": fmt.encode_float(p.lo), "delta_hi": fmt.encode_float(p.hi),
                            "scaling": fmt.encode_vector(p.scaling),
                            "gamma": fmt.encode_float(p.gamma),
                            "P_terms": [fmt.encode_matrix(x) for x in p.P_terms]}
                           | ({} if p.congruence is None
                              else {"congruence": fmt.encode_matrix(p.congruence)})
                           for p in c.pieces],
                "lower_bounds": [{"delta": fmt.encode_float(s.delta),
                                  "gamma": fmt.encode_float(s.gamma_lo),
                                  "omega": fmt.encode_float(s.omega),
                                  "v_real": fmt.encode_vector(np.real(s.v)),
                                  "v_imag": fmt.encode_vector(np.imag(s.v))}
                                 for s in c.samples],
            })
        lo, hi = min(c.lo for c in self.channels), max(c.hi for c in self.channels)
        doc = {
            "format": ROBUST_FORMAT,
            "name": self.name,
            "parameter": {"name": self.parameter["name"],
                          "nominal": fmt.encode_float(self.parameter["nominal"]),
                          "scale": fmt.encode_float(self.parameter["scale"]),
                          "unit": self.parameter.get("unit", "")},
            "claims": {"certified": True, "stable": True,
                       "delta_lo": fmt.encode_float(lo), "delta_hi": fmt.encode_float(hi),
                       "gamma_hi": fmt.encode_float(self.gamma_hi),
                       "gamma_lo": fmt.encode_float(self.gamma_lo or 0.0),
                       "value_range_decimal": [fmt.decimal(v) for v in self.value_range],
                       "gamma_hi_decimal": fmt.decimal(self.gamma_hi),
                       "statement": fmt.ROBUST_STATEMENT},
            "controller": {x: fmt.encode_matrix(self.controller[x]) for x in "abcd"}
            | {"inputs": list(self.controller["inputs"]),
               "outputs": list(self.controller["outputs"]),
               "name": str(self.controller.get("name", ""))},
            "channels": chans,
            "inequality": fmt.ROBUST_INEQUALITY,
            "metadata": dict(self.metadata),
        }
        return fmt.seal(doc)

    def write(self, path: str | Path) -> Path:
        """Write the certificate file; returns its path."""
        import json

        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n",
                        encoding="utf-8")
        return path

    def to_summary(self) -> dict:
        """JSON-ready summary (no matrices)."""
        return {"parameter": self.parameter["name"], "value_range": list(self.value_range),
                "gamma_lo": self.gamma_lo, "gamma_hi": self.gamma_hi,
                "certified": self.certified,
                "channels": [c.to_dict() for c in self.channels]}


def certify_robust(plants: Mapping[str, Plant] | Sequence[tuple[str, Plant]],
                   controller: System, parameter: str, value_range: tuple[float, float], *,
                   options: RobustOptions | None = None, name: str = "",
                   progress: Callable[[str], None] | None = None) -> RobustCertificate:
    """Prove channel bounds of ``controller`` for every parameter value in ``value_range``.

    Parameters
    ----------
    plants : mapping or sequence of (name, Plant)
        Channel plants, each with exactly the parameter ``parameter`` open (its ``w_delta`` /
        ``z_delta`` channels) and the controller's signals among ``u`` / ``y``.
    controller : System
        Fixed controller (it must not read or drive the parameter channel).
    parameter : str
    value_range : (float, float)
        Physical interval, inside the parameter's declared range.
    options : RobustOptions, optional
    progress : callable, optional
        Receives one line per piece.

    Returns
    -------
    RobustCertificate
    """
    from .certificate import controller_blocks

    opts = options or RobustOptions()
    say = progress or (lambda msg: log.info(msg))
    items = list(plants.items()) if isinstance(plants, Mapping) else list(plants)
    if not items:
        raise ChannelError("robust certificate: expected at least one channel plant")
    kb = controller_blocks(controller)
    par = None
    loops = []
    for cname, plant in items:
        blocks, k = lfr_blocks(plant, parameter)
        p = plant.parameter(parameter)
        if par is None:
            par = {"name": p.name, "nominal": float(p.nominal), "scale": float(p.scale),
                   "unit": p.unit}
            lo, hi = (float(v) for v in value_range)
            if not lo <= hi:
                raise ChannelError(f"robust certificate: expected value_range lo <= hi, found "
                                   f"{value_range}")
            d_lo, d_hi = p.to_delta(lo), p.to_delta(hi)
        elif (p.nominal, p.scale) != (par["nominal"], par["scale"]):
            raise ChannelError(f"robust certificate: parameter {parameter!r} differs between "
                               "channel plants")
        K = exact.expand_controller(kb["a"], kb["b"], kb["c"], kb["d"], kb["inputs"],
                                    kb["outputs"], blocks["y"], blocks["u"])
        try:
            M = exact.closed_loop_exact(blocks, K)
        except ZeroDivisionError as exc:
            raise CertificationError(f"robust certificate {cname}: the loop is not well posed")\
                from exc
        Mf = tuple(exact.fmpq_to_float(X) for X in M)
        loops.append((cname, M, Mf, k, blocks))
    # the level below which no channel needs refining: the largest sampled nominal norm
    samplers = [NominalNorms(Mf, k) for _, _, Mf, k, _ in loops]
    norms = [f(d) for f in samplers for d in np.linspace(d_lo, d_hi, 5)]
    level = max([v for v in norms if math.isfinite(v)], default=0.0) * (1.0 + opts.split_tol)
    channels = [_robust_channel(cname, M, Mf, k, d_lo, d_hi, opts, say, blocks, level, f)
                for (cname, M, Mf, k, blocks), f in zip(loops, samplers)]
    meta = {"method": "verified covering by constant-D-scaled robust bounded-real "
                      "inequalities (lmi_codesign.certify.robust)",
            "options": {"max_pieces": opts.max_pieces, "split_tol": opts.split_tol,
                        "certify_rtol": opts.certify_rtol}}
    return RobustCertificate(par, tuple(channels), kb, name, meta)
