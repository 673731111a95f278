"""Independent verifier of ``lmi_codesign.certificate/1`` files.

This module re-checks every claim of a certificate from the data in the file, and nothing else.
It imports only the standard library, numpy, python-flint (through :mod:`.exact`), the file
format (:mod:`.format`) and the exception classes; not cvxpy, not the norm computation, not the
synthesis or certification code. The checks, in order:

1. **integrity** -- the SHA-256 digest of the canonical document matches (any edit after issue,
   even one digit, is rejected as a modification);
2. **the closed loop** -- when the file has a plant and a controller, the closed loop
   ``F_l(P, K)`` is re-derived exactly from their float64 data (taken as exact rationals) and
   must equal the stored rational closed loop entry by entry; optionally the plant and
   controller must equal the user's own (``plant=``, ``controller=``), bit for bit;
3. **the claims** are consistent: ``certified`` and ``stable`` are true, the bounds stored with
   the proofs are the claimed ones, ``gamma_lo <= gamma_hi``;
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

__all__ = ["VerificationReport", "verify_document", "verify_file"]

_PLANT_KEYS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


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


class _Rejected(Exception):
    pass


def _get(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise fmt.UnreadableCertificate(f"{where}: missing field {key!r}")
    return d[key]


def _plant(doc: dict) -> dict[str, Any] | None:
    p = _get(doc, "plant", "certificate")
    if p is None:
        return None
    out: dict[str, Any] = {k: fmt.decode_matrix(_get(p, k, "plant"), f"plant.{k}")
                           for k in _PLANT_KEYS}
    n = out["A"].shape[0]
    nw, nu = out["B1"].shape[1], out["B2"].shape[1]
    nz, ny = out["C1"].shape[0], out["C2"].shape[0]
    want = {"A": (n, n), "B1": (n, nw), "B2": (n, nu), "C1": (nz, n), "C2": (ny, n),
            "D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw), "D22": (ny, nu)}
    for k, shape in want.items():
        if out[k].shape != shape:
            raise fmt.UnreadableCertificate(f"plant.{k}: expected shape {shape}, found "
                                            f"{out[k].shape}")
    for k, count in (("w", nw), ("u", nu), ("z", nz), ("y", ny)):
        out[k] = fmt.decode_names(_get(p, k, "plant"), count, f"plant.{k}")
    return out


def _controller(doc: dict) -> dict[str, Any] | None:
    k = _get(doc, "controller", "certificate")
    if k is None:
        return None
    out: dict[str, Any] = {x: fmt.decode_matrix(_get(k, x, "controller"), f"controller.{x}")
                           for x in ("a", "b", "c", "d")}
    nk, (nu, ny) = out["a"].shape[0], out["d"].shape
    want = {"a": (nk, nk), "b": (nk, ny), "c": (nu, nk), "d": (nu, ny)}
    for x, shape in want.items():
        if out[x].shape != shape:
            raise fmt.UnreadableCertificate(f"controller.{x}: expected shape {shape}, found "
                                            f"{out[x].shape}")
    out["inputs"] = fmt.decode_names(_get(k, "inputs", "controller"), ny, "controller.inputs")
    out["outputs"] = fmt.decode_names(_get(k, "outputs", "controller"), nu,
                                      "controller.outputs")
    return out


def _same_plant(mine: dict, theirs: Mapping[str, Any]) -> str | None:
    for k in _PLANT_KEYS:
        a = np.asarray(theirs[k], dtype=float)
        if a.shape != mine[k].shape or not np.array_equal(a, mine[k]):
            return f"plant block {k} differs from the given plant"
    return None


def _widened(k: Mapping[str, Any], plant: dict) -> tuple[np.ndarray, ...]:
    try:
        return exact.expand_controller(np.asarray(k["a"], float), np.asarray(k["b"], float),
                                       np.asarray(k["c"], float), np.asarray(k["d"], float),
                                       list(k["inputs"]), list(k["outputs"]), plant["y"],
                                       plant["u"])
    except ValueError as exc:
        raise _Rejected(f"controller does not fit the plant: {exc}") from exc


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
    """
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    claims_out: dict[str, Any] = {}

    def reject(msg: str) -> VerificationReport:
        return VerificationReport(False, msg, tuple(checks), claims_out.get("lo"),
                                  claims_out.get("hi"), claims_out.get("stable"),
                                  time.perf_counter() - t0)

    if doc.get("format") != fmt.FORMAT:
        raise fmt.UnreadableCertificate(f"expected format {fmt.FORMAT!r}, found "
                                        f"{doc.get('format')!r}")
    # 1. integrity
    ok = fmt.digest_matches(doc)
    checks.append(("digest", ok))
    if not ok:
        return reject("modified after issue: the SHA-256 digest does not match the content")
    # decode everything (unreadable content raises)
    claims = _get(doc, "claims", "certificate")
    certified, stable = _get(claims, "certified", "claims"), _get(claims, "stable", "claims")
    lo = fmt.decode_float(_get(claims, "gamma_lo", "claims"), "claims.gamma_lo")
    hi = fmt.decode_float(_get(claims, "gamma_hi", "claims"), "claims.gamma_hi")
    claims_out.update(lo=lo, hi=hi, stable=stable if isinstance(stable, bool) else None)
    cl = _get(doc, "closed_loop", "certificate")
    A, B, C, D = (fmt.decode_rational_matrix(_get(cl, k, "closed_loop"), f"closed_loop.{k}")
                  for k in "ABCD")
    n, m, p = A.nrows(), B.ncols(), C.nrows()
    if (A.ncols(), B.nrows(), C.ncols(), D.nrows(), D.ncols()) != (n, n, n, p, m):
        raise fmt.UnreadableCertificate(f"closed_loop: inconsistent shapes A {A.nrows()}x"
                                        f"{A.ncols()}, B {B.nrows()}x{m}, C {p}x{C.ncols()}, D "
                                        f"{D.nrows()}x{D.ncols()}")
    ub, lb = _get(doc, "upper_bound", "certificate"), _get(doc, "lower_bound", "certificate")
    g_ub = fmt.decode_float(_get(ub, "gamma", "upper_bound"), "upper_bound.gamma")
    terms_raw = _get(ub, "P_terms", "upper_bound")
    if not isinstance(terms_raw, list) or not terms_raw:
        raise fmt.UnreadableCertificate("upper_bound.P_terms: expected a non-empty list")
    terms = [fmt.decode_matrix(t, f"upper_bound.P_terms[{i}]") for i, t in enumerate(terms_raw)]
    if any(t.shape != (n, n) for t in terms):
        raise fmt.UnreadableCertificate(f"upper_bound.P_terms: expected {n}x{n} matrices")
    # optional congruence hint G of the definiteness tests (any G is sound: G^T S G > 0
    # implies S > 0); files without it are checked without a hint, as before
    G = None
    if isinstance(ub, dict) and "congruence" in ub:
        G = fmt.decode_matrix(ub["congruence"], "upper_bound.congruence")
        if G.shape != (n, n):
            raise fmt.UnreadableCertificate(f"upper_bound.congruence: expected a {n}x{n} "
                                            f"matrix, found {G.shape[0]}x{G.shape[1]}")
    g_lb = fmt.decode_float(_get(lb, "gamma", "lower_bound"), "lower_bound.gamma")
    omega = fmt.decode_float(_get(lb, "omega", "lower_bound"), "lower_bound.omega",
                             allow_inf=True)
    if omega == -np.inf:
        raise fmt.UnreadableCertificate("lower_bound.omega: expected a float or 'inf', found "
                                        "'-inf'")
    vr, vi = _get(lb, "v_real", "lower_bound"), _get(lb, "v_imag", "lower_bound")
    if not (isinstance(vr, list) and isinstance(vi, list) and len(vr) == len(vi) == m):
        raise fmt.UnreadableCertificate(f"lower_bound.v_real/v_imag: expected {m} entries each")
    v = (np.array([fmt.decode_float(x, "lower_bound.v_real") for x in vr])
         + 1j * np.array([fmt.decode_float(x, "lower_bound.v_imag") for x in vi]))
    mine_p, mine_k = _plant(doc), _controller(doc)
    try:
        # 2. the closed loop is the one of the plant and controller in the file
        if (mine_p is None) != (mine_k is None):
            raise _Rejected("the file has a plant without a controller (or the reverse)")
        if mine_p is not None:
            K = _widened(mine_k, mine_p)
            try:
                derived = exact.closed_loop_exact(mine_p, K)
            except ZeroDivisionError as exc:
                raise _Rejected("the plant/controller loop is not well posed") from exc
            same = all(x == y for x, y in zip(derived, (A, B, C, D)))
            checks.append(("closed loop re-derived from plant and controller", same))
            if not same:
                raise _Rejected("the stored closed loop is not the exact closed loop of the "
                                "stored plant and controller")
        if plant is not None or controller is not None:
            if mine_p is None:
                raise _Rejected("the certificate has no plant/controller to compare with")
            if plant is not None:
                diff = _same_plant(mine_p, plant)
                checks.append(("plant equals the given plant", diff is None))
                if diff:
                    raise _Rejected(f"the certificate is about another plant: {diff}")
            if controller is not None:
                theirs = _widened(controller, mine_p)
                mine = _widened(mine_k, mine_p)
                same = all(a.shape == b.shape and np.array_equal(a, b)
                           for a, b in zip(theirs, mine))
                checks.append(("controller equals the given controller", same))
                if not same:
                    raise _Rejected("the certificate is about another controller")
        # 3. claims consistent
        consistent = (certified is True and stable is True and g_ub == hi and g_lb == lo
                      and 0.0 <= lo <= hi and hi > 0)
        checks.append(("claims consistent", consistent))
        if not consistent:
            raise _Rejected(f"inconsistent claims: certified={certified!r}, stable={stable!r}, "
                            f"gamma_lo={lo!r} (proof for {g_lb!r}), gamma_hi={hi!r} (proof for "
                            f"{g_ub!r}); need certified and stable true, 0 <= gamma_lo <= "
                            "gamma_hi")
        # 4. upper bound and stability
        P: np.ndarray | fmpq_mat = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
        symmetric = (np.array_equal(P, P.T) if isinstance(P, np.ndarray)
                     else P == P.transpose())
        if not symmetric:
            checks.append(("P symmetric", False))
            raise _Rejected("P is not exactly symmetric")
        pos = neg = False
        for bits in (prec, 2 * prec):
            pos, neg = exact.brl_holds(A, B, C, D, P, hi, prec=bits, congruence=G)
            if pos and neg:
                break
        checks.append(("P > 0", pos))
        checks.append(("bounded-real matrix < 0 at gamma_hi", pos and neg))
        if not pos:
            raise _Rejected("P > 0 could not be proven: no proof of stability or of gamma_hi")
        if not neg:
            raise _Rejected(f"the bounded-real inequality at gamma_hi = {hi!r} could not be "
                            "proven: gamma_hi is not shown to bound the norm")
        # 5. lower bound
        if lo > 0:
            if not np.any(v):
                raise _Rejected("gamma_lo > 0 needs a nonzero vector v")
            below = False
            for bits in (prec, 2 * prec):
                ball = exact.gain_lower_bound(A, B, C, D, omega, v, prec=bits)
                with exact.working_precision(bits):
                    below = bool(arb(exact.to_fmpq(lo)) <= ball)
                if below:
                    break
            checks.append(("gamma_lo <= ||G(j omega) v|| / ||v||", below))
            if not below:
                raise _Rejected(f"gamma_lo = {lo!r} is not proven: ||G(j omega) v|| / ||v|| at "
                                f"omega = {omega!r} is not certainly >= gamma_lo")
        else:
            checks.append(("gamma_lo = 0 (trivial)", True))
    except _Rejected as exc:
        return reject(str(exc))
    summary = (f"verified: closed loop stable and {lo!r} <= ||G||_inf <= {hi!r} "
               f"({n} states, {m} inputs, {p} outputs)")
    return VerificationReport(True, summary, tuple(checks), lo, hi, True,
                              time.perf_counter() - t0)


def verify_file(path: str | Path, *, plant: Mapping[str, Any] | None = None,
                controller: Mapping[str, Any] | None = None,
                prec: int = exact.DEFAULT_PREC) -> VerificationReport:
    """Read and verify a certificate file (raises ``UnreadableCertificate`` if unreadable)."""
    return verify_document(fmt.load(path), plant=plant, controller=controller, prec=prec)

