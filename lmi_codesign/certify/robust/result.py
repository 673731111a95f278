"""Options and results of the robust (parameter-interval) certificates, and their file.

The certificate document written by :meth:`RobustCertificate.to_dict` is the format
``lmi_codesign.robust-certificate/2`` checked by :mod:`.robust.verify`: each channel plant is
stored with its parameter channel in physical units (``w_delta = p z_delta``,
:func:`.robust.exact.physical_lfr`), the claims state the plants' identities
(:func:`.verify_data.plant_digest` per channel and :func:`.robust.verify.plant_set_identity`),
the declared requirement set (channels and hard limits) and, for a max-parameter certificate,
the target. Each piece carries the
method of its proof: ``"d-scaling"`` (constant D-scaled bounded-real inequality,
:func:`.robust.exact.scaled_system`; a piece without a ``method`` field is one) or
``"dg-multiplier"`` (dynamic D-G multiplier inequality, :func:`.robust.exact.multiplier_holds`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import CertificationError, StructureError
from .. import format as fmt
from . import exact as rx
from ..verify_data import plant_digest
from .verify import plant_set_identity
from ..tolerances import CERTIFY_RTOL, GRID_MARGIN_REL, SPLIT_TOL_DSCALING, SPLIT_TOL_MULTIPLIER

__all__ = ["RobustOptions", "RobustPiece", "LowerSample", "RobustChannel", "RobustCertificate",
           "ROBUST_FORMAT", "METHODS"]

#: Format identifier of robust certificate files.
ROBUST_FORMAT = fmt.ROBUST_FORMAT
#: Piece methods.
METHODS = ("dg-multiplier", "d-scaling")


@dataclass(frozen=True)
class RobustOptions:
    """Options of the robust covering.

    Parameters
    ----------
    method : {"dg-multiplier", "d-scaling"}
        Proof of each piece: dynamic D-G multipliers for the real repeated parameter
        (default; pieces fall back to the D-scaling where no multiplier is proven) or the
        constant D-scaling alone (the first method, kept for comparison).
    orders : tuple of int
        Multiplier orders tried in turn on a piece (the lags per basis pole) [(1, 2)].
    max_cuts : int
        Frequency cuts of the multiplier search per order and piece [8].
    max_pieces : int
        The narrowest piece is ``1 / max_pieces`` of the interval [256].
    tight_pieces : int
        A proven piece is split for tightness (``split_tol``) only while it is wider than
        ``1 / tight_pieces`` of the interval [8]; pieces that cannot be proven are split down
        to ``1 / max_pieces``. Bounds the work on a channel whose multiplier stays loose (e.g.
        a static peak, where a rational G-scaling vanishes). ``method="d-scaling"`` keeps the
        first rule (tightness down to ``1 / max_pieces``).
    split_tol : float, optional
        A piece is split while its proven bound exceeds the largest sampled nominal norm on it
        by more than this fraction [0.005 with multipliers (measured on ELMO: the tip channel's
        1.7 % gap over [60, 70] kg becomes 0.2 % with 3 pieces), 0.02 for the D-scaling, its
        first default].
    grid : int
        Log-spaced frequencies of the scaling search, besides the closed-loop pole
        frequencies [300].
    certify_rtol : float
        Target tightness of each piece's certificate
        [:data:`~lmi_codesign.certify.tolerances.CERTIFY_RTOL`].
    time_limit : float or None
        Seconds per channel (search + proofs) [300]; pieces left when it runs out are reported
        as not certified.
    margin : float
        Relative margin of the multiplier search's grid SDP (the factor ``1 - margin`` of its
        negative terms, :func:`.robust.multiplier.multiplier_candidate`'s ``rel``), in (0, 1)
        [:data:`~lmi_codesign.certify.tolerances.GRID_MARGIN_REL`, 1e-3]. A multiplier bound
        does not come closer than about ``margin / 2`` (relative) to the piece's norm, so a
        target within that of the norm needs a smaller margin (the max-parameter search sets
        it from the room to its target). Only the search uses it: the proof is exact.
    """

    method: str = "dg-multiplier"
    orders: tuple = (1, 2)
    max_cuts: int = 8
    max_pieces: int = 256
    tight_pieces: int = 8
    split_tol: float | None = None
    grid: int = 300
    certify_rtol: float = CERTIFY_RTOL
    time_limit: float | None = 300.0
    margin: float = GRID_MARGIN_REL

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise StructureError(f"robust options: method must be one of {list(METHODS)}, "
                                 f"found {self.method!r}")
        orders = tuple(self.orders) if isinstance(self.orders, (tuple, list)) else None
        if not orders or any(isinstance(o, bool) or not isinstance(o, int) or not 0 <= o <= 6
                             for o in orders):
            raise StructureError(f"robust options: orders must be a non-empty tuple of integers "
                                 f"in 0..6, found {self.orders!r}")
        object.__setattr__(self, "orders", orders)
        if isinstance(self.max_cuts, bool) or not isinstance(self.max_cuts, int) \
                or self.max_cuts < 0:
            raise StructureError(f"robust options: max_cuts must be an integer >= 0, found "
                                 f"{self.max_cuts!r}")
        if isinstance(self.max_pieces, bool) or int(self.max_pieces) != self.max_pieces \
                or self.max_pieces < 1:
            raise StructureError(f"robust options: max_pieces must be an integer >= 1, found "
                                 f"{self.max_pieces!r}")
        if isinstance(self.tight_pieces, bool) or not isinstance(self.tight_pieces, int) \
                or self.tight_pieces < 1:
            raise StructureError(f"robust options: tight_pieces must be an integer >= 1, found "
                                 f"{self.tight_pieces!r}")
        if isinstance(self.grid, bool) or int(self.grid) != self.grid or self.grid < 10:
            raise StructureError(f"robust options: grid must be an integer >= 10, found "
                                 f"{self.grid!r}")
        if self.split_tol is None:
            object.__setattr__(self, "split_tol", SPLIT_TOL_MULTIPLIER
                               if self.method == "dg-multiplier" else SPLIT_TOL_DSCALING)
        for name in ("split_tol", "certify_rtol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise StructureError(f"robust options: {name} must be positive, found {v!r}")
        if isinstance(self.margin, bool) or not isinstance(self.margin, (int, float)) \
                or not 0.0 < self.margin < 1.0:
            raise StructureError(f"robust options: margin must be in (0, 1), found "
                                 f"{self.margin!r}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise StructureError(f"robust options: time_limit must be positive or None, found "
                                 f"{self.time_limit!r}")


@dataclass(frozen=True, eq=False)
class RobustPiece:
    """One piece ``[lo, hi]`` (normalized ``delta``) of the covering.

    ``gamma`` is the proven bound on the piece (None when not certified); ``P_terms`` prove it
    (``P = sum(P_terms)`` exactly), with ``congruence`` the optional hint of the definiteness
    tests. ``method`` says which inequality: ``"d-scaling"`` (``scaling`` holds ``T``;
    :func:`.robust.exact.scaled_system` at level 1, :func:`.certify.exact.brl_holds`) or
    ``"dg-multiplier"`` (``poles``, ``order``, ``X``, ``Y_upper``;
    :func:`.robust.exact.multiplier_holds` at level ``gamma``).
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
    method: str = "d-scaling"
    poles: tuple = ()
    order: int = 0
    X: np.ndarray | None = field(default=None, repr=False)
    Y_upper: tuple = field(default=(), repr=False)

    def to_dict(self) -> dict:
        out = {"delta_lo": self.lo, "delta_hi": self.hi, "method": self.method,
               "gamma": self.gamma, "certified": self.certified, "reason": self.reason,
               "gamma_estimate": None if math.isnan(self.gamma_estimate) else
               self.gamma_estimate, "time_s": self.time_s}
        if self.method == "d-scaling":
            out["scaling"] = list(self.scaling)
        else:
            out.update(poles=list(self.poles), order=self.order)
        return out

    def document(self) -> dict:
        """The piece as written in the certificate file (certified pieces only)."""
        doc = {"delta_lo": fmt.encode_float(self.lo), "delta_hi": fmt.encode_float(self.hi),
               "method": self.method, "gamma": fmt.encode_float(self.gamma),
               "P_terms": [fmt.encode_matrix(x) for x in self.P_terms]}
        if self.method == "d-scaling":
            doc["scaling"] = fmt.encode_vector(self.scaling)
        else:
            doc["multiplier"] = {"basis": "lag", "poles": fmt.encode_vector(self.poles),
                                 "order": int(self.order), "X": fmt.encode_matrix(self.X),
                                 "Y_upper": fmt.encode_vector(self.Y_upper)}
        if self.congruence is not None:
            doc["congruence"] = fmt.encode_matrix(self.congruence)
        return doc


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
        The LFR plant blocks in physical units (first ``k`` ``w``/``z`` are the parameter
        channel, closed by ``w_delta = p z_delta``; :func:`.robust.exact.physical_lfr`): what
        the certificate stores and proves.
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

    @property
    def orders(self) -> tuple[int, ...]:
        """Multiplier orders of the certified D-G pieces (sorted, distinct)."""
        return tuple(sorted({p.order for p in self.pieces if p.method == "dg-multiplier"
                             and p.certified}))

    def to_dict(self) -> dict:
        return {"name": self.name, "delta_lo": self.lo, "delta_hi": self.hi,
                "gamma_lo": self.gamma_lo, "gamma_hi": self.gamma_hi,
                "certified": self.certified, "reason": self.reason, "time_s": self.time_s,
                "multiplier_orders": list(self.orders),
                "pieces": [p.to_dict() for p in self.pieces]}




@dataclass(frozen=True, eq=False)
class RobustCertificate:
    """Robust certified bounds of several channels over one parameter interval.

    ``gamma_hi`` bounds every channel at every parameter value of ``[value_lo, value_hi]``;
    ``gamma_lo`` is a proven lower bound of the worst channel's norm over the interval.
    ``limits`` names the channels that are hard limits, ``target`` (max-parameter
    certificates) the level every channel is proven to meet, and ``sources`` maps each channel
    to the normalized :class:`~lmi_codesign.plants.Plant` it was issued for (for the channel
    plant set file; not part of the certificate).
    """

    parameter: dict
    channels: tuple
    controller: dict
    name: str = ""
    metadata: dict = field(default_factory=dict)
    limits: tuple = ()
    target: float | None = None
    sources: dict = field(default_factory=dict, repr=False)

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
        return rx.physical_interval(p["nominal"], p["scale"], lo, hi)

    def identities(self) -> tuple[dict[str, str], str]:
        """``({channel: plant_digest}, plant-set identity)`` of the stored physical plants."""
        digests = {c.name: plant_digest(c.plant) for c in self.channels}
        return digests, plant_set_identity(digests, self.parameter)

    def to_dict(self) -> dict[str, Any]:
        """The sealed certificate document (raises if a channel is not certified)."""
        if not self.certified:
            bad = [c.name for c in self.channels if not c.certified]
            raise CertificationError(f"robust certificate {self.name!r}: channels {bad} not "
                                     "certified; no certificate can be written")
        if self.target is not None and not self.gamma_hi <= self.target:
            raise CertificationError(f"robust certificate {self.name!r}: gamma_hi = "
                                     f"{self.gamma_hi!r} does not meet the target "
                                     f"{self.target!r}; no certificate can be written")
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
                "pieces": [p.document() for p in c.pieces],
                "lower_bounds": [{"delta": fmt.encode_float(s.delta),
                                  "gamma": fmt.encode_float(s.gamma_lo),
                                  "omega": fmt.encode_float(s.omega),
                                  "v_real": fmt.encode_vector(np.real(s.v)),
                                  "v_imag": fmt.encode_vector(np.imag(s.v))}
                                 for s in c.samples],
            })
        lo, hi = min(c.lo for c in self.channels), max(c.hi for c in self.channels)
        digests, identity = self.identities()
        claims = {"certified": True, "stable": True,
                  "delta_lo": fmt.encode_float(lo), "delta_hi": fmt.encode_float(hi),
                  "gamma_hi": fmt.encode_float(self.gamma_hi),
                  "gamma_lo": fmt.encode_float(self.gamma_lo or 0.0),
                  "value_range_decimal": [fmt.decimal(v) for v in self.value_range],
                  "gamma_hi_decimal": fmt.decimal(self.gamma_hi),
                  "plants": digests, "identity": identity,
                  "requirements": {"channels": [c.name for c in self.channels],
                                   "limits": [c.name for c in self.channels
                                              if c.name in set(self.limits)]},
                  "statement": fmt.ROBUST_STATEMENT}
        if self.target is not None:
            claims["target"] = fmt.encode_float(self.target)
        doc = {
            "format": ROBUST_FORMAT,
            "name": self.name,
            "parameter": {"name": self.parameter["name"],
                          "nominal": fmt.encode_float(self.parameter["nominal"]),
                          "scale": fmt.encode_float(self.parameter["scale"]),
                          "unit": self.parameter.get("unit", "")},
            "claims": claims,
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



    def bounds(self, names=None) -> tuple[float | None, float | None]:
        """``(gamma_lo, gamma_hi)`` over the channels ``names`` (all when None).

        ``gamma_hi`` is None unless every one of them is certified; ``gamma_lo`` is the
        largest proven lower bound among them (None when there is none).
        """
        chans = [c for c in self.channels if names is None or c.name in names]
        if not chans:
            return None, None
        hi = max(c.gamma_hi for c in chans) if all(c.certified for c in chans) else None
        los = [c.gamma_lo for c in chans if c.gamma_lo is not None]
        return (max(los) if los else None), hi

    @property
    def orders(self) -> tuple[int, ...]:
        """Multiplier orders used by the certified D-G pieces of all channels."""
        return tuple(sorted({o for c in self.channels for o in c.orders}))
