"""Independent verifier of ``lmi_codesign.certificate/1`` files.

This module re-checks every claim of a certificate from the data in the file, and nothing else.
It imports only the standard library, numpy, python-flint (through :mod:`.exact`), the file
format (:mod:`.format`, with the shared reading rules of :mod:`lmi_codesign.strictread`) and the
exception classes; not scipy, not cvxpy, not the norm computation, not the synthesis or
certification code. The checks, in order:

0. **readable** -- the document has exactly the members of the format, each well formed
   (canonical hex floats, rationals in lowest terms, matrix shapes, distinct signal names) and a
   well-formed ``digest`` member; otherwise it is *unreadable*, whatever its digest says;
1. **integrity** -- the SHA-256 digest of the canonical document matches (any edit after issue,
   even one digit, is rejected as a modification);
2. **the closed loop** -- when the file has a plant and a controller, the closed loop
   ``F_l(P, K)`` is re-derived exactly from their float64 data (taken as exact rationals) and
   must equal the stored rational closed loop entry by entry; optionally the plant and
   controller must equal the user's own (``plant=``, ``controller=``), bit for bit; an
   optional ``claims.plant_digest`` (written by every certificate with a plant) must be the
   identity (:func:`.verify_data.plant_digest`) of the stored plant, and is printed in the
   verdict;
3. **the claims** are consistent with the proven data: ``certified`` and ``stable`` are true,
   the bounds stored with the proofs are the claimed ones, ``0 <= gamma_lo <= gamma_hi``, the
   decimal renderings are those of the proven values, ``peak_frequency`` is the lower bound's
   ``omega``, the closed loop's signal names are the plant's ``w`` and ``z``, the stated
   inequality and lower-bound texts are the ones proven, and the derived ``metadata`` values
   (``tightness``, ``method``, ``stability_proof``) follow from the data;
4. **the upper bound and stability** -- ``P = sum(P_terms)`` (exact) is symmetric, ``P > 0`` and
   the gamma-scaled bounded-real matrix at ``gamma_hi`` is ``< 0``, proven in ball arithmetic
   (:func:`.exact.brl_holds`); this proves that the closed loop is stable and
   ``||G||_inf <= gamma_hi``. An optional ``congruence`` matrix ``G`` in the file is only a
   hint: ``G^T P G > 0`` and ``diag(G, I)^T M diag(G, I) < 0`` are proven instead, which
   implies the same for any ``G`` (a proven ``G^T S G > 0`` forces ``G`` nonsingular);
5. **the lower bound** -- a ball enclosing ``||G(j omega) v|| / ||v||`` lies entirely above
   ``gamma_lo`` (:func:`.exact.gain_lower_bound`), which proves ``gamma_lo <= ||G||_inf``.

:func:`verify_file` raises :class:`~.format.UnreadableCertificate` for a file that cannot be read
as a certificate, and otherwise returns a :class:`VerificationReport` (``verified`` true or
false with the reason).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from flint import arb, fmpq_mat

from . import exact
from . import format as fmt
from .verify_data import (PLANT_KEYS, Rejected, check_digest, check_format, controller_data,
                          plant_data, plant_digest, widened)

__all__ = ["VerificationReport", "verify_document", "verify_file"]

_TOP = ("format", "claims", "plant", "controller", "closed_loop", "upper_bound", "lower_bound",
        "digest")
_CLAIMS = ("certified", "stable", "gamma_lo", "gamma_hi", "peak_frequency", "gamma_lo_decimal",
           "gamma_hi_decimal")
#: ``metadata`` members whose value follows from the proven data (checked); the others are
#: provenance (dates, versions, timings, estimates) outside the claims.
_DERIVED_METADATA = ("tightness", "method", "stability_proof")


@dataclass(frozen=True)
class VerificationReport:
    """Outcome of a verification.

    Attributes
    ----------
    verified : bool
        True when every claim was re-proven from the file's data.
    reason : str
        Why it was rejected (or a one-line summary when verified).
    checks : tuple of (str, bool)
        The checks performed, in order, with their outcome.
    gamma_lo, gamma_hi : float or None
        The claimed bounds (proven when ``verified``).
    stable : bool or None
        The claimed stability (proven when ``verified``).
    time_s : float
    """

    verified: bool
    reason: str
    checks: tuple[tuple[str, bool], ...]
    gamma_lo: float | None = None
    gamma_hi: float | None = None
    stable: bool | None = None
    time_s: float = 0.0


def _same_plant(mine: dict, theirs: Mapping[str, Any]) -> str | None:
    for k in PLANT_KEYS:
        a = np.asarray(theirs[k], dtype=float)
        if a.shape != mine[k].shape or not np.array_equal(a, mine[k]):
            return f"plant block {k} differs from the given plant"
    return None


def _decode(doc: dict[str, Any]) -> dict[str, Any]:
    """Every member of the document, decoded (raises ``UnreadableCertificate``)."""
    fmt.members(doc, "certificate", _TOP, ("name", "metadata"))
    if "name" in doc:
        fmt.decode_label(doc["name"], "name")
    claims = fmt.members(doc["claims"], "claims", _CLAIMS, ("plant_digest",))
    if "plant_digest" in claims:
        fmt.decode_label(claims["plant_digest"], "claims.plant_digest")
    out: dict[str, Any] = {"claims": claims}
    out["lo"] = fmt.decode_float(claims["gamma_lo"], "claims.gamma_lo")
    out["hi"] = fmt.decode_float(claims["gamma_hi"], "claims.gamma_hi")
    out["peak"] = fmt.decode_float(claims["peak_frequency"], "claims.peak_frequency",
                                   allow_inf=True)
    for k in ("gamma_lo_decimal", "gamma_hi_decimal"):
        fmt.decode_label(claims[k], f"claims.{k}")
    cl = fmt.members(doc["closed_loop"], "closed_loop", ("A", "B", "C", "D", "inputs",
                                                          "outputs"))
    A, B, C, D = (fmt.decode_rational_matrix(cl[k], f"closed_loop.{k}") for k in "ABCD")
    n, m, p = A.nrows(), B.ncols(), C.nrows()
    if (A.ncols(), B.nrows(), C.ncols(), D.nrows(), D.ncols()) != (n, n, n, p, m):
        raise fmt.UnreadableCertificate(f"closed_loop: inconsistent shapes A {A.nrows()}x"
                                        f"{A.ncols()}, B {B.nrows()}x{m}, C {p}x{C.ncols()}, D "
                                        f"{D.nrows()}x{D.ncols()}")
    out["system"] = (A, B, C, D)
    out["inputs"] = fmt.decode_names(cl["inputs"], m, "closed_loop.inputs")
    out["outputs"] = fmt.decode_names(cl["outputs"], p, "closed_loop.outputs")
    ub = fmt.members(doc["upper_bound"], "upper_bound", ("gamma", "P_terms", "inequality",
                                                         "method"), ("congruence",))
    out["g_ub"] = fmt.decode_float(ub["gamma"], "upper_bound.gamma")
    out["inequality"] = fmt.decode_label(ub["inequality"], "upper_bound.inequality")
    out["method"] = fmt.decode_label(ub["method"], "upper_bound.method")
    terms_raw = ub["P_terms"]
    if not isinstance(terms_raw, list) or not terms_raw:
        raise fmt.UnreadableCertificate("upper_bound.P_terms: expected a non-empty list")
    out["terms"] = [fmt.decode_matrix(t, f"upper_bound.P_terms[{i}]")
                    for i, t in enumerate(terms_raw)]
    if any(t.shape != (n, n) for t in out["terms"]):
        raise fmt.UnreadableCertificate(f"upper_bound.P_terms: expected {n}x{n} matrices")
    # optional congruence hint G of the definiteness tests (any G is sound: G^T S G > 0
    # implies S > 0); files without it are checked without a hint
    out["G"] = None
    if "congruence" in ub:
        G = fmt.decode_matrix(ub["congruence"], "upper_bound.congruence")
        if G.shape != (n, n):
            raise fmt.UnreadableCertificate(f"upper_bound.congruence: expected a {n}x{n} "
                                            f"matrix, found {G.shape[0]}x{G.shape[1]}")
        out["G"] = G
    lb = fmt.members(doc["lower_bound"], "lower_bound", ("gamma", "omega", "v_real", "v_imag",
                                                         "statement"))
    out["g_lb"] = fmt.decode_float(lb["gamma"], "lower_bound.gamma")
    omega = fmt.decode_float(lb["omega"], "lower_bound.omega", allow_inf=True)
    if omega == -np.inf:
        raise fmt.UnreadableCertificate("lower_bound.omega: expected a float or 'inf', found "
                                        "'-inf'")
    out["omega"] = omega
    out["statement"] = fmt.decode_label(lb["statement"], "lower_bound.statement")
    vr, vi = lb["v_real"], lb["v_imag"]
    if not (isinstance(vr, list) and isinstance(vi, list) and len(vr) == len(vi) == m):
        raise fmt.UnreadableCertificate(f"lower_bound.v_real/v_imag: expected {m} entries each")
    out["v"] = (np.array([fmt.decode_float(x, "lower_bound.v_real") for x in vr])
                + 1j * np.array([fmt.decode_float(x, "lower_bound.v_imag") for x in vi]))
    meta = doc.get("metadata", {})
    if not isinstance(meta, dict):
        raise fmt.UnreadableCertificate(f"metadata: expected a JSON object, found "
                                        f"{type(meta).__name__}")
    out["metadata"] = meta
    out["plant"], out["controller"] = plant_data(doc), controller_data(doc)
    out["plant_name"] = doc["plant"].get("name", "") if out["plant"] is not None else ""
    return out


def _bound_fields(d: dict[str, Any], certified: Any, stable: Any) -> list[str]:
    """The readable fields that disagree with the proven data (empty when all agree)."""
    lo, hi = d["lo"], d["hi"]
    bad = []
    if not (certified is True and stable is True):
        bad.append(f"certified={certified!r} and stable={stable!r} (both must be true)")
    if d["g_ub"] != hi or d["g_lb"] != lo:
        bad.append(f"gamma_hi = {hi!r} with a proof for {d['g_ub']!r}, gamma_lo = {lo!r} with "
                   f"a proof for {d['g_lb']!r}")
    if not (0.0 <= lo <= hi and hi > 0):
        bad.append(f"need 0 <= gamma_lo <= gamma_hi and gamma_hi > 0, found {lo!r}, {hi!r}")
    claims = d["claims"]
    for k, x in (("gamma_lo_decimal", lo), ("gamma_hi_decimal", hi)):
        if claims[k] != fmt.decimal(x):
            bad.append(f"claims.{k} = {claims[k]!r} is not the decimal form {fmt.decimal(x)!r} "
                       f"of the proven value")
    if d["peak"] != d["omega"]:
        bad.append(f"claims.peak_frequency = {d['peak']!r} is not the frequency "
                   f"{d['omega']!r} of the lower bound")
    if d["inequality"] != fmt.BRL_INEQUALITY:
        bad.append("upper_bound.inequality is not the text of the inequality that is proven")
    if d["statement"] != fmt.LOWER_STATEMENT:
        bad.append("lower_bound.statement is not the text of the lower bound that is proven")
    plant = d["plant"]
    if plant is not None and (d["inputs"] != plant["w"] or d["outputs"] != plant["z"]):
        bad.append(f"closed_loop.inputs/outputs {list(d['inputs'])}/{list(d['outputs'])} are "
                   f"not the plant's w/z {list(plant['w'])}/{list(plant['z'])}")
    meta = d["metadata"]
    derived = {"tightness": fmt.decimal(hi / lo - 1.0) if lo > 0 else None,
               "method": d["method"], "stability_proof": "bounded-real inequality"}
    for k in _DERIVED_METADATA:
        if k in meta and meta[k] != derived[k]:
            bad.append(f"metadata.{k} = {meta[k]!r}, the proven data give {derived[k]!r}")
    return bad


def _check_closed_loop(d: dict[str, Any], checks: list[tuple[str, bool]]) -> None:
    """2. the stored closed loop is the exact one of the stored plant and controller."""
    mine_p, mine_k = d["plant"], d["controller"]
    if (mine_p is None) != (mine_k is None):
        raise Rejected("the file has a plant without a controller (or the reverse)")
    if mine_p is not None:
        K = widened(mine_k, mine_p)
        try:
            derived = exact.closed_loop_exact(mine_p, K)
        except ZeroDivisionError as exc:
            raise Rejected("the plant/controller loop is not well posed") from exc
        same = all(x == y for x, y in zip(derived, d["system"]))
        checks.append(("closed loop re-derived from plant and controller", same))
        if not same:
            raise Rejected("the stored closed loop is not the exact closed loop of the "
                           "stored plant and controller")


def _check_identity(d: dict[str, Any], checks: list[tuple[str, bool]]) -> str | None:
    """2. (continued) a claimed plant identity is the stored plant's; returns it."""
    claimed = d["claims"].get("plant_digest")
    if claimed is None:
        return None
    if d["plant"] is None:
        checks.append(("claims.plant_digest is the stored plant's identity", False))
        raise Rejected("claims.plant_digest states a plant identity, but the file holds no plant")
    digest = plant_digest(d["plant"])
    checks.append(("claims.plant_digest is the stored plant's identity", claimed == digest))
    if claimed != digest:
        raise Rejected(f"claims.plant_digest {claimed[:16]!r}... is not the identity "
                       f"{digest[:16]}... of the stored plant")
    return digest


def _check_given(d: dict[str, Any], plant: Mapping[str, Any] | None,
                 controller: Mapping[str, Any] | None, checks: list[tuple[str, bool]]) -> None:
    """2. (continued) the file's plant and controller are the user's, when given."""
    if plant is None and controller is None:
        return
    mine_p, mine_k = d["plant"], d["controller"]
    if mine_p is None:
        raise Rejected("the certificate has no plant/controller to compare with")
    if plant is not None:
        diff = _same_plant(mine_p, plant)
        checks.append(("plant equals the given plant", diff is None))
        if diff:
            raise Rejected(f"the certificate is about another plant: {diff}")
    if controller is not None:
        theirs = widened(controller, mine_p)
        mine = widened(mine_k, mine_p)
        same = all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(theirs, mine))
        checks.append(("controller equals the given controller", same))
        if not same:
            raise Rejected("the certificate is about another controller")


def _check_claims(d: dict[str, Any], checks: list[tuple[str, bool]]) -> None:
    """3. the claims are consistent, every readable field the one the proven data give."""
    bad = _bound_fields(d, d["claims"]["certified"], d["claims"]["stable"])
    checks.append(("claims consistent with the proven data", not bad))
    if bad:
        raise Rejected("inconsistent claims: " + "; ".join(bad))


def _check_upper_bound(d: dict[str, Any], prec: int, checks: list[tuple[str, bool]]) -> None:
    """4. ``P`` exactly symmetric, ``P > 0`` and the bounded-real matrix ``< 0`` at gamma_hi.

    The retry at twice the precision is the certifier's (:mod:`.bounds`), kept here as its own
    few lines: the verifier reads only its own modules (trust boundary).
    """
    A, B, C, D = d["system"]
    hi, terms = d["hi"], d["terms"]
    P: np.ndarray | fmpq_mat = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
    symmetric = (np.array_equal(P, P.T) if isinstance(P, np.ndarray)
                 else P == P.transpose())
    if not symmetric:
        checks.append(("P symmetric", False))
        raise Rejected("P is not exactly symmetric")
    pos = neg = False
    for bits in (prec, 2 * prec):
        pos, neg = exact.brl_holds(A, B, C, D, P, hi, prec=bits, congruence=d["G"])
        if pos and neg:
            break
    checks.append(("P > 0", pos))
    checks.append(("bounded-real matrix < 0 at gamma_hi", pos and neg))
    if not pos:
        raise Rejected("P > 0 could not be proven: no proof of stability or of gamma_hi")
    if not neg:
        raise Rejected(f"the bounded-real inequality at gamma_hi = {hi!r} could not be "
                       "proven: gamma_hi is not shown to bound the norm")


def _check_lower_bound(d: dict[str, Any], prec: int, checks: list[tuple[str, bool]]) -> None:
    """5. a ball enclosing ``||G(j omega) v|| / ||v||`` lies entirely above gamma_lo."""
    lo = d["lo"]
    if not lo > 0:
        checks.append(("gamma_lo = 0 (trivial)", True))
        return
    v, omega = d["v"], d["omega"]
    if not np.any(v):
        raise Rejected("gamma_lo > 0 needs a nonzero vector v")
    below = False
    for bits in (prec, 2 * prec):
        ball = exact.gain_lower_bound(*d["system"], omega, v, prec=bits)
        with exact.working_precision(bits):
            below = bool(arb(exact.to_fmpq(lo)) <= ball)
        if below:
            break
    checks.append(("gamma_lo <= ||G(j omega) v|| / ||v||", below))
    if not below:
        raise Rejected(f"gamma_lo = {lo!r} is not proven: ||G(j omega) v|| / ||v|| at "
                       f"omega = {omega!r} is not certainly >= gamma_lo")


def verify_document(doc: dict[str, Any], *, plant: Mapping[str, Any] | None = None,
                    controller: Mapping[str, Any] | None = None,
                    prec: int = exact.DEFAULT_PREC) -> VerificationReport:
    """Verify a parsed certificate (see the module docstring for the checks).

    Parameters
    ----------
    doc : dict
        The parsed JSON document (:func:`.format.load`).
    plant : mapping, optional
        The user's plant as HIFOO blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22``; the
        certificate must be about exactly this plant.
    controller : mapping, optional
        The user's controller ``a, b, c, d, inputs, outputs``; the certificate's controller must
        close the same loop (same widened blocks) bit for bit.
    prec : int
        Ball precision (bits); a failed proof is retried once at twice this precision.

    Raises
    ------
    UnreadableCertificate
        When the document is not a well-formed certificate of this format (checked before
        the digest: a malformed document is unreadable whatever its digest says).
    """
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    check_format(doc, fmt.FORMAT)
    # 0. readable: every member decoded (unreadable content raises)
    d = _decode(doc)
    lo, hi, stable = d["lo"], d["hi"], d["claims"]["stable"]
    try:
        check_digest(doc, checks)
        _check_closed_loop(d, checks)
        identity = _check_identity(d, checks)
        _check_given(d, plant, controller, checks)
        _check_claims(d, checks)
        _check_upper_bound(d, prec, checks)
        _check_lower_bound(d, prec, checks)
    except Rejected as exc:
        return VerificationReport(False, str(exc), tuple(checks), lo, hi,
                                  stable if isinstance(stable, bool) else None,
                                  time.perf_counter() - t0)
    A, B, C = d["system"][:3]
    summary = (f"verified: closed loop stable and {lo!r} <= ||G||_inf <= {hi!r} "
               f"({A.nrows()} states, {B.ncols()} inputs, {C.nrows()} outputs)")
    if identity is not None:
        summary += f"; plant {d['plant_name'] or '(unnamed)'} [sha256 {identity[:16]}...]"

    return VerificationReport(True, summary, tuple(checks), lo, hi, True,
                              time.perf_counter() - t0)


def verify_file(path: str | Path, *, plant: Mapping[str, Any] | None = None,
                controller: Mapping[str, Any] | None = None,
                prec: int = exact.DEFAULT_PREC) -> VerificationReport:
    """Read and verify a certificate file (raises ``UnreadableCertificate`` if unreadable)."""
    return verify_document(fmt.load(path), plant=plant, controller=controller, prec=prec)

