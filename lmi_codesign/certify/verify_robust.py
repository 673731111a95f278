"""Independent verifier of ``lmi_codesign.robust-certificate/1`` files (parameter intervals).

Like :mod:`.verify`, it imports only numpy, python-flint (through :mod:`.exact`), the file
format and the exact LFR algebra of :mod:`.robust_exact`; nothing that produced the design or
the certificate. The checks, in order:

1. **integrity** -- the SHA-256 digest matches;
2. **the loops** -- for every channel, the closed loop ``F_l(P_j, K)`` (the parameter channel
   left open as its first ``k`` inputs/outputs) is derived exactly from the plant and
   controller data of the file;
3. **the covering** -- the pieces of every channel are contiguous (each ends exactly where the
   next begins) and cover the claimed ``[delta_lo, delta_hi]`` inside the parameter's declared
   range ``[-1, 1]``;
4. **the upper bound** -- on every piece, by its ``method``: ``"d-scaling"`` (the default when
   the field is absent): ``P > 0`` and the bounded-real matrix of the exact scaled, re-centred
   loop at level 1 is ``< 0`` (:func:`.exact.brl_holds`); ``"dg-multiplier"``: ``X > 0``, the
   leading block ``P_0 > 0`` and the multiplier matrix ``L(P; X, Y, gamma) < 0`` of the exact
   augmented loop (:func:`.robust_exact.multiplier_holds`; ``Y`` is rebuilt exactly skew from
   its upper triangle). Ball arithmetic, with the piece's optional congruence hint. By the
   theorems of :mod:`.robust_exact` this proves stability and
   ``||T_j(delta)||_inf <= gamma_piece`` for every ``delta`` of the piece; the claimed
   ``gamma_hi`` must be the largest piece bound;
5. **the lower bound** -- at each sample ``delta`` of the interval, a ball enclosing
   ``||T_j(delta, j omega) v|| / ||v||`` lies above the sample's bound; the claimed
   ``gamma_lo`` must not exceed the largest of them.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from flint import arb

from . import exact
from . import format as fmt
from . import robust_exact as rx
from .verify import VerificationReport, _controller, _get, _plant, _Rejected, _widened

__all__ = ["ROBUST_FORMAT", "verify_robust_document", "verify_robust_file"]

ROBUST_FORMAT = fmt.ROBUST_FORMAT


def _f(d: Any, key: str, where: str) -> float:
    return fmt.decode_float(_get(d, key, where), f"{where}.{key}")


def _vector(d: Any, key: str, where: str, count: int) -> np.ndarray:
    v = _get(d, key, where)
    if not isinstance(v, list) or len(v) != count:
        raise fmt.UnreadableCertificate(f"{where}.{key}: expected {count} entries")
    return np.array([fmt.decode_float(x, f"{where}.{key}") for x in v], dtype=float)


def _proves(data, P, prec: int, congruence=None) -> tuple[bool, bool]:
    # the congruence hint only helps the definiteness tests; any hint gives a sound proof
    pos = neg = False
    for bits in (prec, 2 * prec):
        pos, neg = exact.brl_holds(*data, P, 1.0, prec=bits, congruence=congruence)
        if pos and neg:
            break
    return pos, neg


def _multiplier(p: dict, pw: str, k: int):
    """``(poles, order, X, Y)`` of a D-G piece (exact; shapes checked)."""
    mult = _get(p, "multiplier", pw)
    if not isinstance(mult, dict) or mult.get("basis") != "lag":
        raise fmt.UnreadableCertificate(f"{pw}.multiplier: expected an object with basis 'lag'")
    order = _get(mult, "order", f"{pw}.multiplier")
    if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= 6:
        raise fmt.UnreadableCertificate(f"{pw}.multiplier.order: expected an integer in 0..6, "
                                        f"found {order!r}")
    raw = _get(mult, "poles", f"{pw}.multiplier")
    if not isinstance(raw, list) or len(raw) > 8:
        raise fmt.UnreadableCertificate(f"{pw}.multiplier.poles: expected a list of at most 8")
    poles = _vector(mult, "poles", f"{pw}.multiplier", len(raw))
    if not np.all(poles > 0):
        raise _Rejected(f"{pw}: the basis poles must be positive")
    q = k * (1 + order * len(poles)) if order else k
    X = fmt.decode_matrix(_get(mult, "X", f"{pw}.multiplier"), f"{pw}.multiplier.X")
    if X.shape != (q, q) or not np.array_equal(X, X.T):
        raise fmt.UnreadableCertificate(f"{pw}.multiplier.X: expected a symmetric {q}x{q} "
                                        "matrix")
    y = _vector(mult, "Y_upper", f"{pw}.multiplier", q * (q - 1) // 2)
    return (tuple(float(v) for v in poles), order, exact.fmpq_matrix(X),
            rx.skew_from_upper(list(y), q))


def _proves_multiplier(M, k, ends, mult, gamma, P, prec: int, congruence=None
                       ) -> tuple[bool, bool]:
    poles, order, X, Y = mult
    ok = (False, False, False)
    for bits in (prec, 2 * prec):
        ok = rx.multiplier_holds(M, k, ends[0], ends[1], poles, order, X, Y, gamma, P,
                                 prec=bits, congruence=congruence)
        if all(ok):
            break
    return ok[0] and ok[1], ok[2]


def verify_robust_document(doc: dict[str, Any], *, prec: int = exact.DEFAULT_PREC
                           ) -> VerificationReport:
    """Verify a parsed robust certificate (module docstring)."""
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    out: dict[str, Any] = {}

    def reject(msg: str) -> VerificationReport:
        return VerificationReport(False, msg, tuple(checks), out.get("lo"), out.get("hi"),
                                  out.get("stable"), time.perf_counter() - t0)

    if doc.get("format") != ROBUST_FORMAT:
        raise fmt.UnreadableCertificate(f"expected format {ROBUST_FORMAT!r}, found "
                                        f"{doc.get('format')!r}")
    ok = fmt.digest_matches(doc)
    checks.append(("digest", ok))
    if not ok:
        return reject("modified after issue: the SHA-256 digest does not match the content")
    claims = _get(doc, "claims", "certificate")
    d_lo, d_hi = _f(claims, "delta_lo", "claims"), _f(claims, "delta_hi", "claims")
    lo, hi = _f(claims, "gamma_lo", "claims"), _f(claims, "gamma_hi", "claims")
    certified, stable = _get(claims, "certified", "claims"), _get(claims, "stable", "claims")
    out.update(lo=lo, hi=hi, stable=stable if isinstance(stable, bool) else None)
    par = _get(doc, "parameter", "certificate")
    nominal, scale = _f(par, "nominal", "parameter"), _f(par, "scale", "parameter")
    K = _controller(doc)
    if K is None:
        raise fmt.UnreadableCertificate("controller: expected the controller's data")
    chans = _get(doc, "channels", "certificate")
    if not isinstance(chans, list) or not chans:
        raise fmt.UnreadableCertificate("channels: expected a non-empty list")
    try:
        if not (certified is True and stable is True and -1.0 <= d_lo <= d_hi <= 1.0
                and 0.0 <= lo <= hi):
            checks.append(("claims consistent", False))
            raise _Rejected(f"inconsistent claims: certified={certified!r}, stable={stable!r},"
                            f" delta in [{d_lo!r}, {d_hi!r}] (must lie in [-1, 1]), gamma_lo="
                            f"{lo!r}, gamma_hi={hi!r}")
        checks.append(("claims consistent", True))
        piece_max, lower_max, n_pieces = 0.0, 0.0, 0
        for j, ch in enumerate(chans):
            where = f"channels[{j}]"
            name = _get(ch, "name", where)
            plant = _plant(ch)
            if plant is None:
                raise fmt.UnreadableCertificate(f"{where}.plant: expected the plant's data")
            k = _get(ch, "parameter_channels", where)
            if not isinstance(k, int) or isinstance(k, bool) or not (
                    0 < k <= min(plant["B1"].shape[1], plant["C1"].shape[0])):
                raise fmt.UnreadableCertificate(f"{where}.parameter_channels: expected an "
                                                f"integer in 1..size of w and z, found {k!r}")
            try:
                M = exact.closed_loop_exact(plant, _widened(K, plant))
            except ZeroDivisionError as exc:
                raise _Rejected(f"channel {name}: the plant/controller loop is not well "
                                "posed") from exc
            checks.append((f"{name}: closed loop derived from plant and controller", True))
            pieces = _get(ch, "pieces", where)
            if not isinstance(pieces, list) or not pieces:
                raise fmt.UnreadableCertificate(f"{where}.pieces: expected a non-empty list")
            ends = [(_f(p, "delta_lo", f"{where}.pieces[{i}]"),
                     _f(p, "delta_hi", f"{where}.pieces[{i}]")) for i, p in enumerate(pieces)]
            covers = (ends[0][0] == d_lo and ends[-1][1] == d_hi
                      and all(a <= b for a, b in ends)
                      and all(ends[i][1] == ends[i + 1][0] for i in range(len(ends) - 1)))
            checks.append((f"{name}: pieces cover [{d_lo!r}, {d_hi!r}]", covers))
            if not covers:
                raise _Rejected(f"channel {name}: the pieces {ends} do not cover the claimed "
                                f"interval [{d_lo!r}, {d_hi!r}] contiguously")
            for i, p in enumerate(pieces):
                pw = f"{where}.pieces[{i}]"
                g = _f(p, "gamma", pw)
                method = p.get("method", "d-scaling") if isinstance(p, dict) else None
                if method not in ("d-scaling", "dg-multiplier"):
                    raise fmt.UnreadableCertificate(f"{pw}.method: expected 'd-scaling' or "
                                                    f"'dg-multiplier', found {method!r}")
                if method == "d-scaling":
                    t = _vector(p, "scaling", pw, k)
                    if not (g > 0 and np.all(t > 0)):
                        raise _Rejected(f"channel {name} piece {i}: gamma and the scalings "
                                        "must be positive")
                else:
                    mult = _multiplier(p, pw, k)
                    if not g > 0:
                        raise _Rejected(f"channel {name} piece {i}: gamma must be positive")
                terms_raw = _get(p, "P_terms", pw)
                if not isinstance(terms_raw, list) or not terms_raw:
                    raise fmt.UnreadableCertificate(f"{pw}.P_terms: expected a non-empty list")
                terms = [fmt.decode_matrix(x, f"{pw}.P_terms") for x in terms_raw]
                n = M[0].nrows()
                if method == "dg-multiplier":
                    n += 2 * k * mult[1] * len(mult[0])   # the two basis copies
                if any(x.shape != (n, n) for x in terms):
                    raise fmt.UnreadableCertificate(f"{pw}.P_terms: expected {n}x{n} matrices")
                G = p.get("congruence") if isinstance(p, dict) else None
                if G is not None:
                    G = fmt.decode_matrix(G, f"{pw}.congruence")
                    if G.shape != (n, n):
                        raise fmt.UnreadableCertificate(f"{pw}.congruence: expected {n}x{n}")
                P = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
                sym = (np.array_equal(P, P.T) if isinstance(P, np.ndarray)
                       else P == P.transpose())
                if not sym:
                    raise _Rejected(f"channel {name} piece {i}: P is not exactly symmetric")
                try:
                    if method == "d-scaling":
                        data = rx.scaled_system(M, k, ends[i][0], ends[i][1], list(t), g)
                        pos, neg = _proves(data, P, prec, G)
                    else:
                        pos, neg = _proves_multiplier(M, k, ends[i], mult, g, P, prec, G)
                except ZeroDivisionError as exc:
                    raise _Rejected(f"channel {name} piece {i}: loop not well posed at the "
                                    "piece centre") from exc
                except ValueError as exc:
                    raise _Rejected(f"channel {name} piece {i}: {exc}") from exc
                checks.append((f"{name}: piece {i} [{ends[i][0]!r}, {ends[i][1]!r}] "
                               f"gamma <= {g!r}", pos and neg))
                if not (pos and neg):
                    why = "P > 0 not proven" if not pos else "inequality not proven"
                    raise _Rejected(f"channel {name} piece {i}: the robust bounded-real "
                                    f"inequality is not proven ({why})")
                piece_max = max(piece_max, g)
                n_pieces += 1
            for i, s in enumerate(_get(ch, "lower_bounds", where) or []):
                sw = f"{where}.lower_bounds[{i}]"
                d = _f(s, "delta", sw)
                g_s = _f(s, "gamma", sw)
                omega = fmt.decode_float(_get(s, "omega", sw), f"{sw}.omega", allow_inf=True)
                m = plant["B1"].shape[1] - k
                v = _vector(s, "v_real", sw, m) + 1j * _vector(s, "v_imag", sw, m)
                if not d_lo <= d <= d_hi:
                    raise _Rejected(f"channel {name}: lower-bound sample delta = {d!r} is "
                                    "outside the interval")
                if not np.any(v) or omega < 0:
                    raise _Rejected(f"channel {name}: lower-bound sample {i} needs a nonzero v "
                                    "and omega >= 0")
                ball = exact.gain_lower_bound(*rx.closed_at(M, k, d), omega, v, prec=prec)
                with exact.working_precision(prec):
                    below = bool(arb(exact.to_fmpq(g_s)) <= ball)
                checks.append((f"{name}: ||T({d!r})|| >= {g_s!r}", below))
                if not below:
                    raise _Rejected(f"channel {name}: lower bound {g_s!r} at delta = {d!r} is "
                                    "not proven")
                lower_max = max(lower_max, g_s)
        consistent = hi == piece_max and lo <= lower_max
        checks.append(("claimed bounds = proven bounds", consistent))
        if not consistent:
            raise _Rejected(f"claimed gamma_hi = {hi!r} is not the largest proven piece bound "
                            f"{piece_max!r}, or gamma_lo = {lo!r} exceeds the proven "
                            f"{lower_max!r}")
    except _Rejected as exc:
        return reject(str(exc))
    v_lo, v_hi = nominal + scale * d_lo, nominal + scale * d_hi
    summary = (f"verified: for every {par.get('name', 'parameter')} in [{v_lo!r}, {v_hi!r}] "
               f"{par.get('unit', '')} the {len(chans)} closed loops are stable and "
               f"{lo!r} <= max_j sup ||T_j||_inf <= {hi!r} ({n_pieces} pieces)")
    return VerificationReport(True, summary, tuple(checks), lo, hi, True,
                              time.perf_counter() - t0)


def verify_robust_file(path: str | Path, *, prec: int = exact.DEFAULT_PREC
                       ) -> VerificationReport:
    """Read and verify a robust certificate file."""
    return verify_robust_document(fmt.load(path, (ROBUST_FORMAT,)), prec=prec)
