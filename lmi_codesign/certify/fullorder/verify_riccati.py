"""Independent verifier of ``lmi_codesign.fullorder-riccati-certificate/1`` files.

A Riccati full-order certificate claims, like a Farkas one (:mod:`.verify`), that every
internally stabilizing controller of any order of its plant gives
``||T||_inf >= gamma_lo_any_controller``; the proof is that a necessary condition of the
Glover-Doyle characterization of a regular plant fails at that level (:mod:`.riccati_exact`).
The verifier re-derives it from the file alone (standard library, numpy, python-flint and the
format helpers; no solver). Checks, in order:

1. strict JSON and the SHA-256 digest;
2. the members; the claims: ``certified`` true, the decimal equal to the proven hex value,
   the format's statement, ``mode`` ``"riccati"``, ``kind`` one of
   :data:`.riccati_exact.KINDS`, ``claims.plant_digest`` the identity of the file's plant
   (and the stored plant equal to the caller's, bit for bit, when one is given);
3. the proof: integer power-of-two exponents, for each side the kind needs (``X`` and ``Y``
   for ``coupling``, one of them for an indefinite kind, none for an axis kind; the others
   must be null) a rational symmetric solution ``X0``, a rational symmetric ``P`` and positive
   rationals ``kappa``, ``bound``, and a rational column ``vector`` (null for an axis kind);
4. :func:`.riccati_exact.check_riccati` at the claimed level: the exact rank and
   imaginary-axis zero conditions under which the theorem applies (for a one-sided kind on a
   singular plant, that side's and ``D11 = 0``: :func:`.riccati_exact.applies`), the
   enclosures of the stabilizing solutions, and the failing condition.

``metadata`` is outside the claims (not checked, but covered by the digest).
"""

from __future__ import annotations

import time
from typing import Any, Mapping

from .. import exact
from .. import format as fmt
from ..verify_data import Rejected, check_digest, lower_bound_claim_problems, plant_digest
from . import dual_exact as dx
from . import riccati_exact as rx
from .verify_common import FullOrderVerification, check_given_plant, read_members, verdict

__all__ = ["RICCATI_FORMAT", "RICCATI_STATEMENT", "verify_riccati_document"]

#: Format identifier of a Riccati full-order lower-bound certificate.
RICCATI_FORMAT = "lmi_codesign.fullorder-riccati-certificate/1"
#: The claim, in words.
RICCATI_STATEMENT = ("every internally stabilizing controller of any order gives "
                     "||T_zw||_inf >= gamma_lo_any_controller: a necessary condition of the "
                     "Riccati (Glover-Doyle) characterization fails at that level (enclosed "
                     "stabilizing solutions X, Y)")

_MEMBERS = {"format", "claims", "plant", "proof", "metadata", "digest"}
_CLAIMS = {"certified", "gamma_lo_any_controller", "gamma_lo_decimal", "mode", "kind",
           "plant_digest", "statement"}
_PROOF = {"state_exponents", "w_exponent", "z_exponent", "X", "Y", "vector"}
_SIDE = {"solution", "lyapunov", "kappa", "bound"}


def _scalar(d: Any, where: str):
    m = fmt.decode_rational_matrix(d, where)
    if m.nrows() != 1 or m.ncols() != 1:
        raise fmt.UnreadableCertificate(f"{where}: expected a 1 x 1 rational")
    return m[0, 0]


def _side(d: Any, where: str) -> rx.SideProof | None:
    if d is None:
        return None
    if not isinstance(d, dict) or set(d) != _SIDE:
        raise fmt.UnreadableCertificate(f"{where}: expected null or exactly {sorted(_SIDE)}")
    return rx.SideProof(fmt.decode_rational_matrix(d["solution"], f"{where}.solution"),
                        fmt.decode_rational_matrix(d["lyapunov"], f"{where}.lyapunov"),
                        _scalar(d["kappa"], f"{where}.kappa"),
                        _scalar(d["bound"], f"{where}.bound"))


def _read(doc: dict[str, Any]):
    claims, gamma, plant, proof, out = read_members(doc, _MEMBERS, _CLAIMS, _PROOF)
    out["sides"] = {k: s for k in ("X", "Y") if (s := _side(proof[k], f"proof.{k}")) is not None}
    out["vector"] = (None if proof["vector"] is None else
                     fmt.decode_rational_matrix(proof["vector"], "proof.vector"))
    return claims, gamma, plant, out


def _check_claims(claims: dict, gamma: float, plant: dict, checks: list) -> None:
    problems = lower_bound_claim_problems(claims, gamma)
    if claims["statement"] != RICCATI_STATEMENT:
        problems.append("the statement is not the format's")
    if claims["mode"] != "riccati":
        problems.append(f"mode {claims['mode']!r} is not 'riccati'")
    if claims["kind"] not in rx.KINDS:
        problems.append(f"kind {claims['kind']!r} is not one of {list(rx.KINDS)}")
    if not isinstance(claims["plant_digest"], str) or \
            claims["plant_digest"] != plant_digest(plant):
        problems.append("claims.plant_digest is not the identity of the file's plant")
    checks.append(("claims consistent", not problems))
    if problems:
        raise Rejected("inconsistent claims: " + "; ".join(problems))


def _check_proof(plant: dict, proof: dict, gamma: float, kind: str, prec: int,
                 checks: list) -> None:
    d = dx.scaled_data(plant, proof["e"], proof["a"], proof["b"])
    try:
        chk = rx.check_riccati(d, exact.to_fmpq(gamma), kind, proof["sides"], proof["vector"],
                               prec=prec)
    except ValueError as exc:
        raise fmt.UnreadableCertificate(f"proof: {exc}") from exc
    names = (("the theorem's rank conditions (D12 full column rank, D21 full row rank; one "
              "side alone: its own and D11 = 0)", chk.regular),
             ("no invariant zero on the imaginary axis", chk.axis_free),
             ("stabilizing solutions enclosed", chk.enclosed),
             (f"{kind}: the condition fails", chk.fails))
    for name, ok in names:
        checks.append((name, bool(ok)))
        if not ok:
            raise Rejected(f"gamma_lo_any_controller = {gamma!r} is not proven: {name} fails")


def verify_riccati_document(doc: dict[str, Any], *, prec: int = exact.DEFAULT_PREC,
                            plant: Mapping[str, Any] | None = None):
    """Verify a parsed Riccati full-order certificate (module docstring); a
    :class:`.verify.FullOrderVerification` (``mode`` ``"riccati"``), or
    ``UnreadableCertificate`` for a malformed document."""
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    if not isinstance(doc, dict) or doc.get("format") != RICCATI_FORMAT:
        raise fmt.UnreadableCertificate(f"expected format {RICCATI_FORMAT!r}")
    fmt.check_digest_member(doc)
    gamma = None
    try:
        check_digest(doc, checks)
        claims, gamma, stored, proof = _read(doc)
        _check_claims(claims, gamma, stored, checks)
        check_given_plant(stored, plant, checks)
        _check_proof(stored, proof, gamma, claims["kind"], prec, checks)
    except Rejected as exc:
        ok, msg = False, str(exc)
    else:
        ok, msg = True, verdict(doc, claims, gamma, f"Riccati characterization: "
                                f"{claims['kind']} condition fails")
    return FullOrderVerification(ok, msg, tuple(checks), gamma, "riccati",
                                 time.perf_counter() - t0)
