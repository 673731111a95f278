"""Independent verifier of ``lmi_codesign.limit-certificate/1`` files (performance limits).

A limit certificate claims that *every* internally stabilizing controller of its plant (or,
for a DC floor, every one with an integrator on the listed loops) gives
``max_j ||T_j||_inf >= gamma_lo_any_controller``, where ``T_j`` is the ``(z_j, w_j)`` block of
the closed loop ``F_l(P, K)``. This module re-derives the proof from the file alone. It imports
only the standard library, numpy, python-flint (through :mod:`.certify.exact` and
:mod:`.limits.exact`) and the file format helpers (:mod:`.format`); no solver and no synthesis
code. Checks, in order:

1. the document is strict JSON (duplicate keys, NaN/Infinity literals and non-canonical numbers
   make it unreadable) and its SHA-256 digest matches;
2. the plant, the channels (index sets into ``z`` and ``w``), the integral loops and the proof
   data are well formed; the claims name exactly the file's channels, the method agrees with
   the proof (``feedthrough`` iff the frequency is infinite, ``dc-floor`` iff integral loops
   are listed, then at frequency 0), ``assumption`` is the sentence the loops imply, and
   ``gamma_lo_decimal`` equals the proven hex value;
   ``claims.plant_digest`` is the identity (:func:`.verify_data.plant_digest`) of the stored
   plant, and, when the user gives a plant, the stored plant is that plant (same identity;
   otherwise the first block or signal list that differs is named);
3. the proof's ``merge`` (bases of the controls and measurements, with exact rational
   coefficients) is an exact factorization of the plant's control and measurement maps
   (:func:`.limits.exact.check_merge`), so the kept controls span the range of ``P12`` and
   the kept measurements the row space of ``P21``; a Parrott proof's optional ``basis`` (some
   of the kept controls, side "left", or measurements, side "right") spans the channel's
   block exactly at the frequency, decided in rational arithmetic
   (:func:`.rank.check_side_basis`: exact ranks of Rosenbrock matrices); a dual
   proof's optional ``basis`` (``u`` and ``y``, each a list or null) spans ``P12`` over all
   the channels' outputs and ``P21`` over all their disturbances
   (:func:`.rank.check_dual_basis`);
4. the plant is evaluated at the frequency in ball arithmetic
   (:func:`.limits.exact.plant_point`), and the proof (a Parrott vector or dual matrices) is
   re-checked (:func:`.limits.exact.parrott_bound`, :func:`.limits.exact.dual_bound`): the
   claimed bound must lie certainly below the enclosure.

``metadata`` is outside the claims (not checked, but covered by the digest).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from flint import arb

from .. import exact
from .. import format as fmt
from . import exact as lx
from . import rank as lr
from ..verify_data import (PLANT_KEYS, Rejected, check_digest, get_field,
                           lower_bound_claim_problems, plant_data, plant_digest)

__all__ = ["LimitVerification", "loads_limit", "verify_limit_document", "verify_limit_file",
           "assumption_text", "plant_difference", "METHODS"]

#: Methods a limit certificate may name.
METHODS = ("parrott", "dual", "feedthrough", "dc-floor")


@dataclass(frozen=True)
class LimitVerification:
    """Outcome of verifying a limit certificate.

    Attributes
    ----------
    verified : bool
    reason : str
        Why it was rejected, or a one-line summary.
    checks : tuple of (str, bool)
    gamma_lo : float or None
        The claimed bound (proven when ``verified``).
    frequency : float or None
    method : str or None
    time_s : float
    plant_digest : str or None
        The identity of the certificate's plant (recomputed from the stored plant).
    """

    verified: bool
    reason: str
    checks: tuple[tuple[str, bool], ...]
    gamma_lo: float | None = None
    frequency: float | None = None
    method: str | None = None
    time_s: float = 0.0
    plant_digest: str | None = None


def assumption_text(loops: list[tuple[str, str]]) -> str:
    """The controllers a bound holds for (the ``claims.assumption`` sentence)."""
    if not loops:
        return "every internally stabilizing controller"
    pairs = ", ".join(f"{y} -> {u}" for y, u in loops)
    return ("every internally stabilizing controller with an integrator on each loop "
            f"{pairs} (integrator input the measurement, its state driving only that control)")


# ---------------------------------------------------------------------- strict reading
# The limit verifier's own minimal strict reader: the rules of lmi_codesign.strictread (which
# format.loads applies to the other certificates) for duplicate keys and NaN/Infinity, with its
# own messages and no depth limit; kept as is so that the verdicts' messages do not change.
def _pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in items:
        if k in out:
            raise fmt.UnreadableCertificate(f"duplicate key {k!r}")
        out[k] = v
    return out


def _no_constants(name: str) -> Any:
    raise fmt.UnreadableCertificate(f"the JSON literal {name} is not allowed in a certificate")


def loads_limit(text: str, where: str = "certificate") -> dict[str, Any]:
    """Parse a limit certificate strictly (duplicate keys and NaN/Infinity are unreadable)."""
    try:
        doc = json.loads(text, object_pairs_hook=_pairs, parse_constant=_no_constants)
    except (ValueError, RecursionError) as exc:
        raise fmt.UnreadableCertificate(f"{where}: not valid JSON ({exc})") from exc
    if not isinstance(doc, dict) or doc.get("format") != lx.LIMIT_FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise fmt.UnreadableCertificate(f"{where}: expected format {lx.LIMIT_FORMAT!r}, found "
                                        f"{found!r}")
    return doc


def _plant(doc: dict) -> dict[str, Any]:
    p = plant_data(doc)
    if p is None:
        raise fmt.UnreadableCertificate("plant: a limit certificate must hold its plant, found "
                                        "null")
    return p


def _indices(v: Any, size: int, where: str) -> tuple[int, ...]:
    if (not isinstance(v, list) or not v or not all(isinstance(i, int) and not isinstance(i, bool)
                                                    and 0 <= i < size for i in v)
            or len(set(v)) != len(v)):
        raise fmt.UnreadableCertificate(f"{where}: expected a non-empty list of distinct "
                                        f"indices in [0, {size}), found {v!r}")
    return tuple(v)


def _channels(doc: dict, plant: dict) -> list[tuple[str, tuple[int, ...], tuple[int, ...]]]:
    raw = get_field(doc, "channels", "certificate")
    if not isinstance(raw, list) or not raw:
        raise fmt.UnreadableCertificate("channels: expected a non-empty list")
    out = []
    for i, ch in enumerate(raw):
        name = get_field(ch, "name", f"channels[{i}]")
        if not isinstance(name, str) or set(ch) != {"name", "z", "w"}:
            raise fmt.UnreadableCertificate(f"channels[{i}]: expected an object with exactly "
                                            "'name' (a string), 'z' and 'w'")
        out.append((name, _indices(ch["z"], len(plant["z"]), f"channels[{i}].z"),
                    _indices(ch["w"], len(plant["w"]), f"channels[{i}].w")))
    names = [c[0] for c in out]
    if len(set(names)) != len(names):
        raise fmt.UnreadableCertificate(f"channels: names {names} are not distinct")
    return out


def _loops(doc: dict, plant: dict) -> list[tuple[str, str]]:
    raw = get_field(doc, "integral_loops", "certificate")
    if not isinstance(raw, list):
        raise fmt.UnreadableCertificate("integral_loops: expected a list")
    out = []
    for i, lp in enumerate(raw):
        if not isinstance(lp, dict) or set(lp) != {"y", "u"}:
            raise fmt.UnreadableCertificate(f"integral_loops[{i}]: expected an object with "
                                            "exactly 'y' and 'u'")
        y, u = lp["y"], lp["u"]
        if y not in plant["y"] or u not in plant["u"]:
            raise fmt.UnreadableCertificate(f"integral_loops[{i}]: {y!r} -> {u!r} is not a "
                                            f"plant measurement -> control pair (y = "
                                            f"{list(plant['y'])}, u = {list(plant['u'])})")
        out.append((y, u))
    if len({y for y, _ in out}) != len(out) or len({u for _, u in out}) != len(out):
        raise fmt.UnreadableCertificate("integral_loops: measurements and controls must be "
                                        "distinct")
    return out


def _complex_vector(d: Any, size: int, where: str) -> np.ndarray:
    if not isinstance(d, dict) or set(d) != {"real", "imag"}:
        raise fmt.UnreadableCertificate(f"{where}: expected an object with exactly 'real' and "
                                        "'imag'")
    re, im = d["real"], d["imag"]
    if not (isinstance(re, list) and isinstance(im, list) and len(re) == len(im) == size):
        raise fmt.UnreadableCertificate(f"{where}: expected {size} entries each")
    return (np.array([fmt.decode_float(x, f"{where}.real") for x in re])
            + 1j * np.array([fmt.decode_float(x, f"{where}.imag") for x in im]))


def _complex_matrix(d: Any, shape: tuple[int, int], where: str) -> np.ndarray:
    if not isinstance(d, dict) or set(d) != {"real", "imag"}:
        raise fmt.UnreadableCertificate(f"{where}: expected an object with exactly 'real' and "
                                        "'imag'")
    re = fmt.decode_matrix(d["real"], f"{where}.real")
    im = fmt.decode_matrix(d["imag"], f"{where}.imag")
    if re.shape != shape or im.shape != shape:
        raise fmt.UnreadableCertificate(f"{where}: expected {shape[0]}x{shape[1]} matrices, "
                                        f"found {re.shape} and {im.shape}")
    return re + 1j * im


# ---------------------------------------------------------------------- verification
_MEMBERS = {"format", "claims", "plant", "channels", "integral_loops", "proof", "metadata",
            "digest"}
_CLAIMS = {"certified", "gamma_lo_any_controller", "gamma_lo_decimal", "frequency", "method",
           "channels", "assumption", "plant_digest"}
_MERGE = {"u", "u_coef", "y", "y_coef"}


def _index_list(v: Any) -> bool:
    """``v`` is None or a list of non-negative integers (signal indices)."""
    return v is None or (isinstance(v, list) and all(
        isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in v))


def _check_format(doc: dict[str, Any]) -> None:
    """The format identifier and exactly the members of the format (else unreadable)."""
    if doc.get("format") != lx.LIMIT_FORMAT:
        raise fmt.UnreadableCertificate(f"expected format {lx.LIMIT_FORMAT!r}, found "
                                        f"{doc.get('format')!r}")
    if set(doc) != _MEMBERS:
        raise fmt.UnreadableCertificate(f"certificate: expected exactly the members "
                                        f"{sorted(_MEMBERS)}, found {sorted(doc)}")


def _read_claims(doc: dict[str, Any]) -> tuple[dict[str, Any], float, float, Any]:
    """The claims member and its decoded bound and frequency (else unreadable)."""
    claims = get_field(doc, "claims", "certificate")
    if not isinstance(claims, dict) or set(claims) != _CLAIMS:
        raise fmt.UnreadableCertificate(f"claims: expected exactly {sorted(_CLAIMS)}")
    gamma = fmt.decode_float(claims["gamma_lo_any_controller"], "claims.gamma_lo_any_controller")
    omega = fmt.decode_float(claims["frequency"], "claims.frequency", allow_inf=True)
    return claims, gamma, omega, claims["method"]


def _read_merge(proof: dict[str, Any]) -> lx.Merge:
    """``proof.merge``: the bases (lists of signal indices) and their rational coefficients
    (unreadable when malformed; whether they are right is checked later)."""
    m = proof["merge"]
    if not isinstance(m, dict) or set(m) != _MERGE:
        raise fmt.UnreadableCertificate(f"proof.merge: expected an object with exactly "
                                        f"{sorted(_MERGE)}")
    for key in ("u", "y"):
        v = m[key]
        if not (isinstance(v, list) and all(isinstance(i, int) and not isinstance(i, bool)
                                            and i >= 0 for i in v)):
            raise fmt.UnreadableCertificate(f"proof.merge.{key}: expected a list of signal "
                                            f"indices, found {v!r}")
    return lx.Merge(tuple(m["u"]), fmt.decode_rational_matrix(m["u_coef"], "proof.merge.u_coef"),
                    tuple(m["y"]), fmt.decode_rational_matrix(m["y_coef"], "proof.merge.y_coef"))


def _read_proof(doc: dict[str, Any], channels: list) -> dict[str, Any]:
    """2. the proof data, well formed: a Parrott vector or one dual matrix per channel."""
    proof = get_field(doc, "proof", "certificate")
    kind = get_field(proof, "kind", "proof")
    if kind == "parrott":
        if set(proof) - {"basis"} != {"kind", "channel", "side", "vector", "merge"}:
            raise fmt.UnreadableCertificate("proof: a Parrott proof has exactly 'kind', "
                                            "'channel', 'side', 'vector' and 'merge' (and "
                                            "optionally 'basis')")
        k, side = proof["channel"], proof["side"]
        if not (isinstance(k, int) and not isinstance(k, bool) and 0 <= k < len(channels)):
            raise fmt.UnreadableCertificate(f"proof.channel: expected an index in [0, "
                                            f"{len(channels)}), found {k!r}")
        if side not in ("left", "right", "right-merged"):
            raise fmt.UnreadableCertificate(f"proof.side: expected 'left', 'right' or "
                                            f"'right-merged', found {side!r}")
        size = len(channels[k][2]) if side == "left" else len(channels[k][1])
        vec = _complex_vector(proof["vector"], size, "proof.vector")
        basis = proof.get("basis")
        if basis is not None and not (isinstance(basis, list) and all(
                isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in basis)):
            raise fmt.UnreadableCertificate(f"proof.basis: expected a list of signal indices, "
                                            f"found {basis!r}")
        return {"kind": kind, "k": k, "side": side, "vec": vec, "merge": _read_merge(proof),
                "basis": basis}
    if kind == "dual":
        if (set(proof) - {"basis"} != {"kind", "merged", "Z", "merge"}
                or not isinstance(proof["merged"], bool)):
            raise fmt.UnreadableCertificate("proof: a dual proof has exactly 'kind', 'merged' "
                                            "(a boolean), 'Z' and 'merge' (and optionally "
                                            "'basis')")
        Zraw = proof["Z"]
        if not isinstance(Zraw, list) or len(Zraw) != len(channels):
            raise fmt.UnreadableCertificate(f"proof.Z: expected {len(channels)} matrices (one "
                                            "per channel)")
        Zs = [_complex_matrix(zr, (len(c[1]), len(c[2])), f"proof.Z[{i}]")
              for i, (zr, c) in enumerate(zip(Zraw, channels))]
        basis = proof.get("basis")
        if basis is not None and not (isinstance(basis, dict) and set(basis) == {"u", "y"}
                                      and all(_index_list(basis[k]) for k in ("u", "y"))):
            raise fmt.UnreadableCertificate(f"proof.basis: expected {{'u': indices or null, "
                                            f"'y': indices or null}}, found {basis!r}")
        return {"kind": kind, "merged": proof["merged"], "Zs": Zs, "merge": _read_merge(proof),
                "basis": basis}
    raise fmt.UnreadableCertificate(f"proof.kind: expected 'parrott' or 'dual', found "
                                    f"{kind!r}")


def _check_claims(claims: dict[str, Any], gamma: float, omega: float, kind: str,
                  channels: list, loops: list[tuple[str, str]],
                  checks: list[tuple[str, bool]]) -> None:
    """2. the claims are consistent with the data and the proof."""
    method = claims["method"]
    problems = lower_bound_claim_problems(claims, gamma)
    if claims["channels"] != [c[0] for c in channels]:
        problems.append(f"claims.channels {claims['channels']!r} are not the file's "
                        f"channels {[c[0] for c in channels]!r}")
    if omega < 0:
        problems.append(f"frequency {omega!r} is negative")
    if method not in METHODS:
        problems.append(f"method {method!r} is not one of {list(METHODS)}")
    elif loops and (method != "dc-floor" or omega != 0):
        problems.append("integral loops are listed, so the method must be 'dc-floor' at "
                        "frequency 0")
    elif method == "dc-floor" and not loops:
        problems.append("method 'dc-floor' needs integral loops")
    elif (method == "feedthrough") != math.isinf(omega):
        problems.append("method 'feedthrough' goes with an infinite frequency and only "
                        "with it")
    elif method in ("parrott", "dual") and method != kind:
        problems.append(f"method {method!r} with a {kind!r} proof")
    if claims["assumption"] != assumption_text(loops):
        problems.append(f"assumption {claims['assumption']!r} is not "
                        f"{assumption_text(loops)!r}")
    checks.append(("claims consistent", not problems))
    if problems:
        raise Rejected("inconsistent claims: " + "; ".join(problems))


def _check_basis(plant: dict[str, Any], channels: list, loops: list[tuple[str, str]],
                 proof: dict[str, Any], omega: float, checks: list[tuple[str, bool]]
                 ) -> list | None:
    """3. a proof's ``basis`` spans its block exactly (:mod:`.rank`); its positions
    among the kept controls / measurements (a Parrott proof), or ``[(u positions, y
    positions)]`` (a dual proof); None without a basis."""
    basis = proof.get("basis")
    if basis is None:
        return None
    mg = proof["merge"]
    if loops:
        problem = "a basis is not allowed with integral loops (the DC floor)"
    elif proof["kind"] == "dual":
        problem = lr.check_dual_basis(plant, omega, [(c[1], c[2]) for c in channels],
                                      mg.u_basis, mg.y_basis, basis["u"], basis["y"])
    else:
        _, z, w = channels[proof["k"]]
        problem = lr.check_side_basis(plant, omega, proof["side"], z, w, mg.u_basis,
                                      mg.y_basis, basis)
    checks.append(("basis of the projected block exact", problem is None))
    if problem:
        raise Rejected(f"wrong basis in proof.basis: {problem}")
    if proof["kind"] == "dual":
        return [[None if basis[k] is None else [list(kept).index(i) for i in basis[k]]
                 for k, kept in (("u", mg.u_basis), ("y", mg.y_basis))]]
    kept = list(mg.u_basis if proof["side"] == "left" else mg.y_basis)
    return [kept.index(i) for i in basis]


def _check_bound(plant: dict[str, Any], channels: list, loops: list[tuple[str, str]],
                 proof: dict[str, Any], gamma: float, omega: float, prec: int,
                 checks: list[tuple[str, bool]]) -> None:
    """3.-4. the merge, exact, and the bound, re-derived in ball arithmetic at the frequency
    (retried at ``2 prec``)."""
    kind = proof["kind"]
    integral = None
    if loops:
        integral = ([plant["y"].index(y) for y, _ in loops],
                    [plant["u"].index(u) for _, u in loops])
    problem = lx.check_merge(plant, omega, integral, proof["merge"])
    checks.append(("merge of controls / measurements exact", problem is None))
    if problem:
        raise Rejected(f"wrong merge in proof.merge: {problem}")
    positions = _check_basis(plant, channels, loops, proof, omega, checks)
    below = False
    why = ""
    for bits in (prec, 2 * prec):
        with exact.working_precision(bits):
            try:
                point = lx.plant_point(plant, omega, integral, proof["merge"])
                if kind == "parrott":
                    _, z, w = channels[proof["k"]]
                    ball = lx.parrott_bound(point, z, w, proof["side"], proof["vec"],
                                            positions)
                else:
                    if positions is not None:
                        point = lx.restrict(point, *positions[0])
                    ball = lx.dual_bound(point, [(c[1], c[2]) for c in channels], proof["Zs"],
                                         proof["merged"])
            except lx.PointError as exc:
                why = str(exc)
                continue
            below = bool(arb(exact.to_fmpq(gamma)) <= ball)
            why = (f"the enclosure {ball.str(5, radius=False)} is not certainly >= "
                   f"{gamma!r}")
        if below:
            break
    checks.append((f"{kind} bound >= gamma_lo at the frequency", below))
    if not below:
        raise Rejected(f"gamma_lo_any_controller = {gamma!r} is not proven: {why}")


def plant_difference(mine: Mapping[str, Any], theirs: Mapping[str, Any]) -> str | None:
    """None when two plants (blocks ``A .. D22`` and names ``w, u, z, y``) are the same
    plant, bit for bit; else the first block or signal list that differs, and how."""
    for k in PLANT_KEYS:
        a, b = np.asarray(mine[k], dtype=float), np.asarray(theirs[k], dtype=float)
        if a.shape != b.shape:
            return f"block {k} has shape {a.shape} in the certificate, {b.shape} in the file"
        diff = np.argwhere(~((a == b) & (np.signbit(a) == np.signbit(b))))
        if diff.size:
            i, j = (int(x) for x in diff[0])
            return (f"block {k} differs at entry ({i}, {j}): {float(a[i, j])!r} in the "
                    f"certificate, {float(b[i, j])!r} in the file ({len(diff)} entries differ)")
    for k in ("w", "u", "z", "y"):
        a, b = [str(x) for x in mine[k]], [str(x) for x in theirs[k]]
        if a != b:
            return f"signals {k} are {a} in the certificate, {b} in the file"
    return None


def _check_identity(claims: dict[str, Any], plant: dict[str, Any],
                    given: Mapping[str, Any] | None, checks: list[tuple[str, bool]]) -> str:
    """2. the claimed plant identity is the stored plant's, and the stored plant is the
    user's (when given); returns the identity."""
    digest = plant_digest(plant)
    ok = claims["plant_digest"] == digest
    checks.append(("claims.plant_digest is the stored plant's identity", ok))
    if not ok:
        raise Rejected(f"claims.plant_digest {str(claims['plant_digest'])[:16]!r}... is not the "
                       f"identity {digest[:16]}... of the stored plant")
    if given is not None:
        diff = plant_difference(plant, given)
        checks.append(("plant equals the given plant", diff is None))
        if diff:
            raise Rejected(f"the certificate is about another plant "
                           f"(sha256 {digest[:16]}..., the file's "
                           f"{plant_digest(given)[:16]}...): {diff}")
    return digest


def verify_limit_document(doc: dict[str, Any], *, prec: int = exact.DEFAULT_PREC,
                          plant: Mapping[str, Any] | None = None) -> LimitVerification:
    """Verify a parsed limit certificate (module docstring); raises ``UnreadableCertificate``
    for a malformed document, returns a :class:`LimitVerification` otherwise.

    ``plant`` (optional) is the user's plant as blocks ``A .. D22`` and names ``w, u, z, y``:
    the certificate must be about exactly this plant.
    """
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    seen: dict[str, Any] = {}
    _check_format(doc)
    try:
        check_digest(doc, checks)
        claims, gamma, omega, method = _read_claims(doc)
        seen.update(gamma=gamma, omega=omega, method=method if isinstance(method, str) else None)
        stored = _plant(doc)
        channels = _channels(doc, stored)
        loops = _loops(doc, stored)
        proof = _read_proof(doc, channels)
        if not isinstance(claims["plant_digest"], str):
            raise fmt.UnreadableCertificate("claims.plant_digest: expected a string")
        _check_claims(claims, gamma, omega, proof["kind"], channels, loops, checks)
        seen["digest"] = _check_identity(claims, stored, plant, checks)
        _check_bound(stored, channels, loops, proof, gamma, omega, prec, checks)
    except Rejected as exc:
        ok, msg = False, str(exc)
    else:
        where = "infinite frequency" if math.isinf(omega) else f"omega = {omega!r} rad/s"
        name = doc["plant"].get("name", "")
        ok, msg = True, (f"verified: plant {name or '(unnamed)'} [sha256 "
                         f"{seen['digest'][:16]}...]: max over channels "
                         f"{[c[0] for c in channels]} of ||T_j||_inf >= {gamma!r} for "
                         f"{assumption_text(loops)} ({method} bound at {where})")
    return LimitVerification(ok, msg, tuple(checks), seen.get("gamma"), seen.get("omega"),
                             seen.get("method"), time.perf_counter() - t0, seen.get("digest"))


def verify_limit_file(path: str | Path, *, prec: int = exact.DEFAULT_PREC,
                      plant: Mapping[str, Any] | None = None) -> LimitVerification:
    """Read and verify a limit certificate file (``UnreadableCertificate`` if unreadable);
    ``plant`` as in :func:`verify_limit_document`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise fmt.UnreadableCertificate(f"{path}: cannot read ({exc})") from exc
    return verify_limit_document(loads_limit(text, str(path)), prec=prec, plant=plant)
