"""Issue the certified full-order lower bound ``L``: a Farkas or a Riccati certificate.

Two proof kinds, both sealed (:func:`lmi_codesign.certify.format.seal`) and issued only after
the independent verifier (:mod:`.verify`) accepted the issued text:

* ``lmi_codesign.fullorder-certificate/1``: infeasibility of the elimination LMIs
  (:func:`.dual.dual_lower_bound`), any plant;
* ``lmi_codesign.fullorder-riccati-certificate/1``: a failing condition of the Riccati
  characterization (:func:`.riccati_lower.riccati_lower_bound`), regular plants only.

The Riccati proof is tried first: with the float Riccati optimum ``target`` of a regular plant
on both sides (when it proves a level within :data:`RICCATI_ENOUGH` of the target the Farkas
search is skipped), and on singular plants with ``D11 = 0`` on each regular side alone (the
full-information or full-control bound). Otherwise both run, the Farkas search above the
Riccati level, and the larger verified level is ``L``.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from flint import fmpq_mat

from ...errors import CertificationError
from ...plants import Plant
from .. import format as fmt
from ..certificate import encode_plant, plant_blocks
from ..verify_data import plant_digest
from . import verify as fv
from . import verify_riccati as vr
from .dual import DualResult, dual_lower_bound
from .riccati_lower import RiccatiLower, riccati_lower_bound

__all__ = ["FullOrderLower", "certified_lower", "RICCATI_ENOUGH"]

#: Relative distance to the float Riccati optimum within which a verified Riccati bound makes
#: the Farkas search unnecessary (it cannot prove more than the optimum).
RICCATI_ENOUGH = 1e-5


@dataclass(frozen=True)
class FullOrderLower:
    """A certified full-order lower bound (``level`` None: nothing proven).

    Attributes
    ----------
    level : float or None
        Every stabilizing controller of any order has ``||T||_inf >= level`` (verified).
    document : dict or None
        The sealed certificate (only when verified).
    dual : DualResult or None
        The Farkas search result (dual optimum, mode, back-off, why it failed); None when it
        was skipped (a Riccati bound at the optimum).
    verification : FullOrderVerification or None
    time_s : float
        CPU time of search, proof and verification.
    riccati : RiccatiLower or None
        The Riccati search result (regular plants).
    """

    level: float | None
    document: dict | None
    dual: DualResult | None
    verification: Any = None
    time_s: float = 0.0
    riccati: RiccatiLower | None = None

    @property
    def mode(self) -> str | None:
        """``"riccati"``, or the Farkas certificate's mode (``full``, ``R``, ``S``); None
        when nothing is proven."""
        if self.document is not None and self.document["format"] == vr.RICCATI_FORMAT:
            return "riccati"
        return None if self.dual is None or self.level is None else self.dual.mode

    @property
    def reason(self) -> str:
        """Why each search stopped (both, when both ran)."""
        out = [] if self.dual is None else [f"Farkas: {self.dual.reason}"]
        if self.riccati is not None:
            out.append(f"Riccati: {self.riccati.reason}")
        return "; ".join(out)

    @property
    def free_directions(self) -> str:
        return "" if self.dual is None else self.dual.free_directions

    def write(self, path: str | Path) -> Path:
        """Write the certificate (only a verified one exists)."""
        if self.document is None:
            raise CertificationError("no full-order certificate was issued (nothing proven)")
        path = Path(path)
        path.write_text(json.dumps(self.document, indent=1) + "\n", encoding="utf-8")
        return path


def _document(pb: dict, r: DualResult) -> dict[str, Any]:
    e, a, b = r.scaling
    doc = {
        "format": fv.FULLORDER_FORMAT,
        "claims": {"certified": True, "gamma_lo_any_controller": fmt.encode_float(r.level),
                   "gamma_lo_decimal": float(r.level), "mode": r.mode,
                   "plant_digest": plant_digest(pb), "statement": fv.STATEMENT},
        "plant": encode_plant(pb),
        "proof": {"state_exponents": [int(x) for x in e], "w_exponent": int(a),
                  "z_exponent": int(b),
                  **{k: fmt.encode_rational_matrix(getattr(r, k))
                     for k in ("N12", "N21", "Z1", "Z2", "Z12")}},
        "metadata": {"dual_optimum": r.dual_optimum, "backoff": r.backoff,
                     "search": r.reason},
    }
    return fmt.seal(doc)


def _riccati_document(pb: dict, r: RiccatiLower) -> dict[str, Any]:
    e, a, b = r.scaling

    def side(k: str):
        s = r.sides.get(k)
        return None if s is None else {
            "solution": fmt.encode_rational_matrix(s.X),
            "lyapunov": fmt.encode_rational_matrix(s.P),
            **{m: fmt.encode_rational_matrix(fmpq_mat(1, 1, [getattr(s, m)]))
               for m in ("kappa", "bound")}}

    doc = {
        "format": vr.RICCATI_FORMAT,
        "claims": {"certified": True, "gamma_lo_any_controller": fmt.encode_float(r.level),
                   "gamma_lo_decimal": float(r.level), "mode": "riccati", "kind": r.kind,
                   "plant_digest": plant_digest(pb), "statement": vr.RICCATI_STATEMENT},
        "plant": encode_plant(pb),
        "proof": {"state_exponents": [int(x) for x in e], "w_exponent": int(a),
                  "z_exponent": int(b), "X": side("X"), "Y": side("Y"),
                  "vector": None if r.vector is None else fmt.encode_rational_matrix(r.vector)},
        "metadata": {"step_below_float_optimum": r.step, "enclosure_radii": list(r.radii)},
    }
    return fmt.seal(doc)


def _issued(doc: dict):
    """The verifier's report on the issued text of ``doc``."""
    return fv.verify_fullorder_document(fv.loads_fullorder(json.dumps(doc)))


def _riccati(pb: dict, target: float | None, floor: float | None):
    """The best verified Riccati bound: both sides at the float optimum ``target`` of a regular
    plant, else each side alone where ``D11 = 0`` and that side is regular (the
    full-information or full-control bound); ``(RiccatiLower, document, verification)``, the
    last two None when nothing was verified or the level is not above ``floor`` (then no
    document is issued at all)."""
    if target is not None:
        runs = [riccati_lower_bound(pb, target)]
    elif not np.any(np.asarray(pb["D11"], float)):
        runs = [riccati_lower_bound(pb, None, side=k) for k in ("X", "Y")]
    else:
        return None, None, None
    best = max((r for r in runs if r.level is not None), key=lambda r: r.level, default=None)
    if best is None:
        return runs[0], None, None
    if floor is not None and not best.level > floor:
        return best, None, None     # a level at or below the floor is not worth a certificate
    doc = _riccati_document(pb, best)
    ver = _issued(doc)
    return (best, doc, ver) if ver.verified else (best, None, ver)


def certified_lower(plant: Plant, *, solver: str = "CLARABEL",
                    time_limit: float | None = None, target: float | None = None,
                    floor: float | None = None, riccati: bool = True) -> FullOrderLower:
    """The certified full-order lower bound of ``plant`` (module docstring).

    ``target``: the float Riccati optimum of a regular plant (it also steers the coupled
    Farkas search, :func:`.dual.dual_lower_bound`); None: the Farkas search alone.
    ``riccati``: False for the Farkas certificate alone (no Riccati proof is tried).
    ``floor``: a level already proven otherwise (the frequency-wise limit); no certificate at
    or below it is issued (the Farkas search does not try such levels), so ``level`` can be
    None where only such levels would have been proven.

    Returns a :class:`FullOrderLower`; ``level`` is None when no level could be proven
    (``reason`` says why). A certificate is issued only after :mod:`.verify` accepted it.
    """
    t0 = time.process_time()
    pb = plant_blocks(plant)
    ric, rdoc, rver = _riccati(pb, target, floor) if riccati else (None, None, None)
    if rdoc is not None and target is not None and ric.level >= target * (1.0 - RICCATI_ENOUGH):
        return FullOrderLower(ric.level, rdoc, None, rver, time.process_time() - t0, ric)
    if rdoc is not None:
        floor = ric.level if floor is None else max(floor, ric.level)
    r = dual_lower_bound(pb, solver=solver, time_limit=time_limit, target=target, floor=floor)
    doc = ver = None
    if r.level is not None:
        doc = _document(pb, r)
        ver = _issued(doc)
    fl = r.level if ver is not None and ver.verified else None
    if rdoc is not None and (fl is None or ric.level > fl):
        return FullOrderLower(ric.level, rdoc, r, rver, time.process_time() - t0, ric)
    if fl is None:
        return FullOrderLower(None, None, r, ver, time.process_time() - t0, ric)
    return FullOrderLower(r.level, doc, r, ver, time.process_time() - t0, ric)
