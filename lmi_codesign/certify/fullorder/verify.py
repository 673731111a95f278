"""Independent verifier of ``lmi_codesign.fullorder-certificate/1`` files (full-order bound).

A full-order certificate claims that *every* internally stabilizing controller, of any order,
of its plant gives ``||T||_inf >= gamma_lo_any_controller`` (``T`` the ``w -> z`` closed loop),
because the elimination LMIs are infeasible at that level (:mod:`.dual_exact`). This module
re-derives the proof from the file alone; it imports only the standard library, numpy,
python-flint (through :mod:`lmi_codesign.certify.exact` and :mod:`.dual_exact`) and the format
helpers -- no solver, no search code. Checks, in order:

1. strict JSON and the SHA-256 digest (:mod:`lmi_codesign.certify.format`);
2. the members, the claims (``certified`` true, the decimal equal to the proven hex value, the
   statement and the mode one of the known ones), the plant, and ``claims.plant_digest``
   equal to the identity of the file's plant (:func:`.verify_data.plant_digest`), as in limit
   and closed-loop certificates; when the caller gives a plant, the stored plant must equal it
   bit for bit (the first differing block is named, :func:`.limits.verify.plant_difference`);
3. the proof: integer power-of-two exponents, exact null-space columns, rational multipliers of
   the right shapes; the mode agrees with the zero pattern of the multipliers;
4. :func:`.dual_exact.check_dual` at the claimed level: exact null spaces, definiteness in ball
   arithmetic, and a positive exact margin.

``metadata`` is outside the claims (not checked, but covered by the digest).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping

from flint import fmpq_mat

from .. import exact
from .. import format as fmt
from ..verify_data import Rejected, check_digest, lower_bound_claim_problems, plant_digest
from . import dual_exact as dx
from .verify_common import FullOrderVerification, check_given_plant, read_members, verdict
from .verify_riccati import RICCATI_FORMAT, verify_riccati_document

__all__ = ["FULLORDER_FORMAT", "STATEMENT", "MODES", "FullOrderVerification",
           "verify_fullorder_document", "verify_fullorder_file", "loads_fullorder"]

#: Format identifier of a full-order lower-bound certificate.
FULLORDER_FORMAT = "lmi_codesign.fullorder-certificate/1"
#: The claim, in words.
STATEMENT = ("every internally stabilizing controller of any order gives ||T_zw||_inf >= "
             "gamma_lo_any_controller: the elimination LMIs are infeasible at that level "
             "(Farkas multipliers Z1, Z2, Z12)")
#: Certificate modes: the coupled conditions, or a one-sided relaxation.
MODES = ("full", "R", "S")

_MEMBERS = {"format", "claims", "plant", "proof", "metadata", "digest"}
_CLAIMS = {"certified", "gamma_lo_any_controller", "gamma_lo_decimal", "mode", "plant_digest",
           "statement"}
_PROOF = {"state_exponents", "w_exponent", "z_exponent", "N12", "N21", "Z1", "Z2", "Z12"}
def loads_fullorder(text: str, where: str = "certificate") -> dict[str, Any]:
    """Parse a full-order certificate (either proof kind) under the strict reading rules."""
    return fmt.loads(text, where, (FULLORDER_FORMAT, RICCATI_FORMAT))


def _read(doc: dict[str, Any]) -> tuple[dict, float, dict, dict]:
    claims, gamma, plant, proof, out = read_members(doc, _MEMBERS, _CLAIMS, _PROOF)
    for k in ("N12", "N21", "Z1", "Z2", "Z12"):
        out[k] = fmt.decode_rational_matrix(proof[k], f"proof.{k}")
    return claims, gamma, plant, out


def _check_claims(claims: dict, gamma: float, plant: dict, proof: dict,
                  checks: list[tuple[str, bool]]) -> None:
    problems = lower_bound_claim_problems(claims, gamma)
    if claims["statement"] != STATEMENT:
        problems.append("the statement is not the format's")
    mode = claims["mode"]
    zero = (lambda M: M == fmpq_mat(M.nrows(), M.ncols()))
    pattern = ("R" if zero(proof["Z2"]) else "S" if zero(proof["Z1"]) else "full") \
        if zero(proof["Z12"]) else "full"
    if mode not in MODES:
        problems.append(f"mode {mode!r} is not one of {list(MODES)}")
    elif mode != pattern:
        problems.append(f"mode {mode!r} does not match the multipliers (they are {pattern!r})")
    if claims["plant_digest"] != plant_digest(plant):
        problems.append("claims.plant_digest is not the identity of the file's plant")
    checks.append(("claims consistent", not problems))
    if problems:
        raise Rejected("inconsistent claims: " + "; ".join(problems))


def _check_proof(plant: dict, proof: dict, gamma: float, prec: int,
                 checks: list[tuple[str, bool]]) -> str:
    d = dx.scaled_data(plant, proof["e"], proof["a"], proof["b"])
    try:
        chk = dx.check_dual(d, exact.to_fmpq(gamma), proof["N12"], proof["N21"], proof["Z1"],
                            proof["Z2"], proof["Z12"], prec=prec)
    except ValueError as exc:
        raise fmt.UnreadableCertificate(f"proof: {exc}") from exc
    for name, ok in (("N12, N21 in the exact null spaces", chk.null_ok), ("Z1 > 0", chk.z1_pd),
                     ("Z2 > 0", chk.z2_pd), ("Z3 > 0", chk.z3_pd),
                     ("c(gamma) > 0", chk.margin is not None and chk.margin > 0)):
        checks.append((name, bool(ok)))
        if not ok:
            raise Rejected(f"gamma_lo_any_controller = {gamma!r} is not proven: {name} fails")
    return f"{float(chk.ratio):.9g}" if chk.ratio is not None else "-"


def verify_fullorder_document(doc: dict[str, Any], *, prec: int = exact.DEFAULT_PREC,
                              plant: Mapping[str, Any] | None = None) -> FullOrderVerification:
    """Verify a parsed full-order certificate (module docstring).

    Parameters
    ----------
    doc : dict
        The parsed document (:func:`loads_fullorder`).
    prec : int
        Ball-arithmetic precision [bits].
    plant : mapping, optional
        Plant blocks (:func:`lmi_codesign.certify.certificate.plant_blocks`) the certificate
        must be about; the first differing block is named when it is not.

    Returns
    -------
    FullOrderVerification
        ``UnreadableCertificate`` is raised for a malformed document instead.

    A document of the Riccati proof kind (``lmi_codesign.fullorder-riccati-certificate/1``)
    goes to :func:`.verify_riccati.verify_riccati_document`.
    """
    if isinstance(doc, dict) and doc.get("format") == RICCATI_FORMAT:
        return verify_riccati_document(doc, prec=prec, plant=plant)
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    if not isinstance(doc, dict) or doc.get("format") != FULLORDER_FORMAT:
        raise fmt.UnreadableCertificate(f"expected format {FULLORDER_FORMAT!r}")
    fmt.check_digest_member(doc)
    gamma = mode = None
    try:
        check_digest(doc, checks)
        claims, gamma, stored, proof = _read(doc)
        mode = claims["mode"] if isinstance(claims["mode"], str) else None
        _check_claims(claims, gamma, stored, proof, checks)
        check_given_plant(stored, plant, checks)
        ratio = _check_proof(stored, proof, gamma, prec, checks)
    except Rejected as exc:
        ok, msg = False, str(exc)
    else:
        ok, msg = True, verdict(doc, claims, gamma, f"{mode} elimination conditions; the "
                                f"multipliers rule out levels up to {ratio}")
    return FullOrderVerification(ok, msg, tuple(checks), gamma, mode, time.perf_counter() - t0)


def verify_fullorder_file(path: str | Path, *, prec: int = exact.DEFAULT_PREC,
                          plant: Mapping[str, Any] | None = None) -> FullOrderVerification:
    """Read and verify a full-order certificate file (``UnreadableCertificate`` if unreadable)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise fmt.UnreadableCertificate(f"{path}: cannot read ({exc})") from exc
    return verify_fullorder_document(loads_fullorder(text, str(path)), prec=prec, plant=plant)
