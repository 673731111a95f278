"""Independent verifier of ``lmi_codesign.robust-certificate/2`` files (parameter intervals).

Like :mod:`.certify.verify`, it imports only numpy, python-flint (through
:mod:`.certify.exact`), the file format and the exact LFR algebra of :mod:`.robust.exact`;
nothing that produced the design or the certificate. The checks, in order:

0. **readable** -- exactly the members of the format, each well formed, the parameter's
   ``scale`` positive (otherwise the document is *unreadable*, whatever its digest says;
   files of the first format ``/1``, whose nominal and scale were bound to no proof, are
   unreadable with the advice to re-issue them);
1. **integrity** -- the SHA-256 digest matches;
2. **the loops** -- for every channel, the closed loop ``F_l(P_j, K)`` (the parameter channel
   left open as its first ``k`` inputs/outputs) is derived exactly from the plant and
   controller data of the file. The plants are stored in **physical units** (the parameter
   channel closes as ``w_delta = p z_delta``, ``p`` in the parameter's unit); the loop in the
   normalized ``delta`` is derived from them exactly with the file's ``nominal`` and ``scale``
   (:func:`.robust.exact.normalized_loop`: ``p = nominal + scale * delta``), so the pieces and
   samples below prove statements about the physical values, and an edit of ``nominal`` or
   ``scale`` changes the loop they must prove;
3. **the covering** -- the pieces of every channel are contiguous (each ends exactly where the
   next begins) and cover the claimed ``[delta_lo, delta_hi]`` inside the parameter's declared
   range ``[-1, 1]``;
4. **the upper bound** -- on every piece, by its ``method``: ``"d-scaling"`` (the default when
   the field is absent): ``P > 0`` and the bounded-real matrix of the exact scaled, re-centred
   loop at level 1 is ``< 0`` (:func:`.certify.exact.brl_holds`); ``"dg-multiplier"``:
   ``X > 0``, the leading block ``P_0 > 0`` and the multiplier matrix
   ``L(P; X, Y, gamma) < 0`` of the exact augmented loop
   (:func:`.robust.exact.multiplier_holds`; ``Y`` is rebuilt exactly skew from its upper
   triangle). Ball arithmetic, with the piece's optional congruence hint. By the theorems of
   :mod:`.robust.exact` this proves stability and
   ``||T_j(delta)||_inf <= gamma_piece`` for every ``delta`` of the piece;
5. **the lower bound** -- at each sample ``delta`` of the interval, a ball enclosing
   ``||T_j(delta, j omega) v|| / ||v||`` lies above the sample's bound; the claimed
   ``gamma_lo`` must be the largest of them;
6. **the readable fields** -- each channel's ``gamma_hi`` / ``gamma_lo`` are its largest piece
   bound and largest proven sample, the claimed bounds the largest over the channels, the
   decimal renderings (``gamma_hi_decimal``, ``value_range_decimal`` = ``nominal + scale *
   delta`` in float64) those of the proven values, and the statement and inequality texts the
   ones proven (:data:`.format.ROBUST_STATEMENT`, :data:`.format.ROBUST_INEQUALITY`).
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from flint import arb

from .. import exact
from .. import format as fmt
from . import exact as rx
from ..verify import VerificationReport
from ..verify_data import (PLANT_KEYS, Rejected, check_digest, check_format, controller_data,
                           plant_data, plant_digest, widened)

__all__ = ["ROBUST_FORMAT", "verify_robust_document", "verify_robust_file",
           "plant_set_identity", "IDENTITY_PREFIX"]

ROBUST_FORMAT = fmt.ROBUST_FORMAT
#: Hex digits of the plant-set identity printed in the verdict.
IDENTITY_PREFIX = 12

_TOP = ("format", "parameter", "claims", "controller", "channels", "inequality", "digest")
_CLAIMS = ("certified", "stable", "delta_lo", "delta_hi", "gamma_hi", "gamma_lo",
           "value_range_decimal", "gamma_hi_decimal", "plants", "identity", "requirements",
           "statement")
_HEX64 = re.compile(r"^[0-9a-f]{64}$")


def plant_set_identity(digests: Mapping[str, str], parameter: Mapping[str, Any]) -> str:
    """The identity of what a robust certificate is about: SHA-256 (hex) of the canonical JSON
    of the channels' plant digests (:func:`.verify_data.plant_digest`, by channel name) and the
    parameter's ``name``, ``unit``, ``nominal`` and ``scale`` (exact hex floats)."""
    body = {"channels": {str(k): str(v) for k, v in digests.items()},
            "parameter": {"name": str(parameter["name"]), "unit": str(parameter["unit"]),
                          "nominal": fmt.encode_float(parameter["nominal"]),
                          "scale": fmt.encode_float(parameter["scale"])}}
    return fmt.compute_digest(body)
_CHANNEL = ("name", "plant", "parameter_channels", "gamma_hi", "gamma_lo", "pieces",
            "lower_bounds")


def _f(d: dict, key: str, where: str, allow_inf: bool = False) -> float:
    return fmt.decode_float(d[key], f"{where}.{key}", allow_inf=allow_inf)


def _vector(d: dict, key: str, where: str, count: int) -> np.ndarray:
    v = d[key]
    if not isinstance(v, list) or len(v) != count:
        raise fmt.UnreadableCertificate(f"{where}.{key}: expected {count} entries")
    return np.array([fmt.decode_float(x, f"{where}.{key}") for x in v], dtype=float)


def _proves(data, P, prec: int, congruence=None) -> tuple[bool, bool]:
    # the certifier's retry at twice the precision (certify.bounds), kept as the verifier's own
    # few lines: a verifier reads only the modules of its trust boundary
    # the congruence hint only helps the definiteness tests; any hint gives a sound proof
    pos = neg = False
    for bits in (prec, 2 * prec):
        pos, neg = exact.brl_holds(*data, P, 1.0, prec=bits, congruence=congruence)
        if pos and neg:
            break
    return pos, neg


def _multiplier(mult: Any, where: str, k: int) -> tuple:
    """``(poles, order, X, Y)`` of a D-G piece (exact; shapes checked)."""
    fmt.members(mult, where, ("basis", "poles", "order", "X", "Y_upper"))
    if mult["basis"] != "lag":
        raise fmt.UnreadableCertificate(f"{where}.basis: expected 'lag', found "
                                        f"{mult['basis']!r}")
    order = mult["order"]
    if isinstance(order, bool) or not isinstance(order, int) or not 0 <= order <= 6:
        raise fmt.UnreadableCertificate(f"{where}.order: expected an integer in 0..6, found "
                                        f"{order!r}")
    raw = mult["poles"]
    if not isinstance(raw, list) or len(raw) > 8:
        raise fmt.UnreadableCertificate(f"{where}.poles: expected a list of at most 8 numbers")
    poles = _vector(mult, "poles", where, len(raw))
    q = k * (1 + order * len(poles)) if order else k
    X = fmt.decode_matrix(mult["X"], f"{where}.X")
    if X.shape != (q, q):
        raise fmt.UnreadableCertificate(f"{where}.X: expected a {q}x{q} matrix")
    y = _vector(mult, "Y_upper", where, q * (q - 1) // 2)
    return tuple(float(v) for v in poles), order, X, y


def _proves_multiplier(M, k: int, ends, mult, gamma: float, P, prec: int, congruence=None
                       ) -> tuple[bool, bool]:
    """The D-G multiplier inequality of a piece (:func:`.robust.exact.multiplier_holds`)."""
    poles, order, X, y = mult
    Xq, Y = exact.fmpq_matrix(X), rx.skew_from_upper(list(y), X.shape[0])
    ok = (False, False, False)
    for bits in (prec, 2 * prec):
        ok = rx.multiplier_holds(M, k, ends[0], ends[1], poles, order, Xq, Y, gamma, P,
                                 prec=bits, congruence=congruence)
        if all(ok):
            break
    return ok[0] and ok[1], ok[2]


def _piece(p: Any, where: str, k: int, n: int) -> dict[str, Any]:
    method = p.get("method", "d-scaling") if isinstance(p, dict) else None
    if method not in ("d-scaling", "dg-multiplier"):
        raise fmt.UnreadableCertificate(f"{where}.method: expected 'd-scaling' or "
                                        f"'dg-multiplier', found {method!r}")
    proof = ("scaling",) if method == "d-scaling" else ("method", "multiplier")
    fmt.members(p, where, ("delta_lo", "delta_hi", "gamma", "P_terms") + proof,
                ("congruence", "method"))
    out = {"lo": _f(p, "delta_lo", where), "hi": _f(p, "delta_hi", where),
           "gamma": _f(p, "gamma", where), "method": method}
    if method == "d-scaling":
        out["scaling"] = _vector(p, "scaling", where, k)
    else:
        out["multiplier"] = _multiplier(p["multiplier"], f"{where}.multiplier", k)
        poles, order = out["multiplier"][:2]
        n = n + 2 * k * order * len(poles)        # the two copies of the basis states
    terms_raw = p["P_terms"]
    if not isinstance(terms_raw, list) or not terms_raw:
        raise fmt.UnreadableCertificate(f"{where}.P_terms: expected a non-empty list")
    out["terms"] = [fmt.decode_matrix(x, f"{where}.P_terms[{i}]")
                    for i, x in enumerate(terms_raw)]
    if any(x.shape != (n, n) for x in out["terms"]):
        raise fmt.UnreadableCertificate(f"{where}.P_terms: expected {n}x{n} matrices")
    out["G"] = None
    if "congruence" in p:
        out["G"] = fmt.decode_matrix(p["congruence"], f"{where}.congruence")
        if out["G"].shape != (n, n):
            raise fmt.UnreadableCertificate(f"{where}.congruence: expected {n}x{n}")
    return out


def _sample(s: Any, where: str, m: int) -> dict[str, Any]:
    fmt.members(s, where, ("delta", "gamma", "omega", "v_real", "v_imag"))
    return {"delta": _f(s, "delta", where), "gamma": _f(s, "gamma", where),
            "omega": _f(s, "omega", where, allow_inf=True),
            "v": _vector(s, "v_real", where, m) + 1j * _vector(s, "v_imag", where, m)}


def _channel(ch: Any, where: str, nk: int) -> dict[str, Any]:
    """One channel, decoded; ``nk``: the controller's order (the loop has plant + nk states)."""
    fmt.members(ch, where, _CHANNEL)
    out: dict[str, Any] = {"name": fmt.decode_label(ch["name"], f"{where}.name")}
    plant = plant_data(ch, f"{where}.plant")
    if plant is None:
        raise fmt.UnreadableCertificate(f"{where}.plant: expected the plant's data")
    k = ch["parameter_channels"]
    if not isinstance(k, int) or isinstance(k, bool) or not (
            0 < k <= min(plant["B1"].shape[1], plant["C1"].shape[0])):
        raise fmt.UnreadableCertificate(f"{where}.parameter_channels: expected an integer in "
                                        f"1..size of w and z, found {k!r}")
    out.update(plant=plant, k=k, gamma_hi=_f(ch, "gamma_hi", where),
               gamma_lo=_f(ch, "gamma_lo", where))
    pieces = ch["pieces"]
    if not isinstance(pieces, list) or not pieces:
        raise fmt.UnreadableCertificate(f"{where}.pieces: expected a non-empty list")
    n = plant["A"].shape[0] + nk
    out["pieces"] = [_piece(p, f"{where}.pieces[{i}]", k, n) for i, p in enumerate(pieces)]
    samples = ch["lower_bounds"]
    if not isinstance(samples, list):
        raise fmt.UnreadableCertificate(f"{where}.lower_bounds: expected a list")
    m = plant["B1"].shape[1] - k
    out["samples"] = [_sample(x, f"{where}.lower_bounds[{i}]", m) for i, x in enumerate(samples)]
    return out


def _identities(claims: dict[str, Any]) -> dict[str, Any]:
    """``claims.plants``, ``claims.identity`` and ``claims.requirements``, decoded."""
    plants = claims["plants"]
    if not (isinstance(plants, dict) and plants and all(
            isinstance(v, str) and _HEX64.match(v) for v in plants.values())):
        raise fmt.UnreadableCertificate("claims.plants: expected an object mapping each channel "
                                        "name to the 64 hex digits of its plant digest")
    ident = claims["identity"]
    if not (isinstance(ident, str) and _HEX64.match(ident)):
        raise fmt.UnreadableCertificate("claims.identity: expected 64 lower-case hex digits")
    req = fmt.members(claims["requirements"], "claims.requirements", ("channels", "limits"))
    chans = req["channels"]
    names = fmt.decode_names(chans, len(chans) if isinstance(chans, list) else -1,
                             "claims.requirements.channels")
    lims = req["limits"]
    limits = fmt.decode_names(lims, len(lims) if isinstance(lims, list) else -1,
                              "claims.requirements.limits")
    return {"plants": dict(plants), "identity": ident, "requirements": names,
            "limits": limits}


def _decode(doc: dict[str, Any]) -> dict[str, Any]:
    """Every member of a robust certificate, decoded (raises ``UnreadableCertificate``)."""
    fmt.members(doc, "certificate", _TOP, ("name", "metadata"))
    if "name" in doc:
        fmt.decode_label(doc["name"], "name")
    if "metadata" in doc and not isinstance(doc["metadata"], dict):
        raise fmt.UnreadableCertificate("metadata: expected a JSON object")
    claims = fmt.members(doc["claims"], "claims", _CLAIMS, ("target",))
    out: dict[str, Any] = {"claims": claims}
    for key in ("delta_lo", "delta_hi", "gamma_lo", "gamma_hi"):
        out[key] = _f(claims, key, "claims")
    out["target"] = _f(claims, "target", "claims") if "target" in claims else None
    out.update(_identities(claims))
    for key in ("gamma_hi_decimal", "statement"):
        fmt.decode_label(claims[key], f"claims.{key}")
    vr = claims["value_range_decimal"]
    if not (isinstance(vr, list) and len(vr) == 2 and all(isinstance(x, str) for x in vr)):
        raise fmt.UnreadableCertificate(f"claims.value_range_decimal: expected two decimal "
                                        f"strings, found {vr!r}")
    par = fmt.members(doc["parameter"], "parameter", ("name", "nominal", "scale", "unit"))
    out["parameter"] = {"name": fmt.decode_label(par["name"], "parameter.name"),
                        "unit": fmt.decode_label(par["unit"], "parameter.unit"),
                        "nominal": _f(par, "nominal", "parameter"),
                        "scale": _f(par, "scale", "parameter")}
    if not out["parameter"]["scale"] > 0:
        raise fmt.UnreadableCertificate(f"parameter.scale: expected a positive finite number, "
                                        f"found {out['parameter']['scale']!r}")
    fmt.decode_label(doc["inequality"], "inequality")
    out["controller"] = controller_data(doc)
    if out["controller"] is None:
        raise fmt.UnreadableCertificate("controller: expected the controller's data")
    chans = doc["channels"]
    if not isinstance(chans, list) or not chans:
        raise fmt.UnreadableCertificate("channels: expected a non-empty list")
    nk = out["controller"]["a"].shape[0]
    out["channels"] = [_channel(ch, f"channels[{j}]", nk) for j, ch in enumerate(chans)]
    names = [c["name"] for c in out["channels"]]
    if len(set(names)) != len(names):
        raise fmt.UnreadableCertificate(f"channels: expected distinct channel names, found "
                                        f"{names}")
    return out


def _claims_agree(d: dict[str, Any], piece_max: float, lower_max: float) -> list[str]:
    """Readable fields that disagree with the proven data (empty when all agree)."""
    c, par = d["claims"], d["parameter"]
    bad = []
    if d["gamma_hi"] != piece_max or d["gamma_lo"] != lower_max:
        bad.append(f"claimed gamma_hi = {d['gamma_hi']!r} and gamma_lo = {d['gamma_lo']!r} "
                   f"are not the proven {piece_max!r} (largest piece bound) and "
                   f"{lower_max!r} (largest proven sample)")
    if c["gamma_hi_decimal"] != fmt.decimal(d["gamma_hi"]):
        bad.append(f"claims.gamma_hi_decimal = {c['gamma_hi_decimal']!r} is not the decimal "
                   f"form {fmt.decimal(d['gamma_hi'])!r} of gamma_hi")
    values = [fmt.decimal(v) for v in rx.physical_interval(
        par["nominal"], par["scale"], d["delta_lo"], d["delta_hi"])]
    if c["value_range_decimal"] != values:
        bad.append(f"claims.value_range_decimal = {c['value_range_decimal']!r} is not "
                   f"nominal + scale * [delta_lo, delta_hi] = {values!r} (rounded inwards)")
    if c["statement"] != fmt.ROBUST_STATEMENT:
        bad.append("claims.statement is not the text of the claim that is proven")
    return bad


def _check_about(d: dict[str, Any], checks: list[tuple[str, bool]]) -> None:
    """7. the identities, the requirement set and the target are those of the stored data."""
    names = [ch["name"] for ch in d["channels"]]
    digests = {ch["name"]: plant_digest(ch["plant"]) for ch in d["channels"]}
    missing = [n for n in d["requirements"] if n not in names]
    extra = [n for n in names if n not in d["requirements"]]
    bad = []
    if missing or extra:
        bad.append(f"the channels {names} are not the declared requirement set "
                   f"{list(d['requirements'])} (missing {missing}, not declared {extra})")
    if not set(d["limits"]) <= set(d["requirements"]):
        bad.append(f"the hard limits {list(d['limits'])} are not all declared channels")
    if d["plants"] != digests:
        wrong = sorted(set(d["plants"]) ^ set(digests)) + sorted(
            n for n in digests if n in d["plants"] and d["plants"][n] != digests[n])
        bad.append(f"claims.plants is not the plant digest of the stored channel plants "
                   f"(channels {wrong})")
    elif d["identity"] != plant_set_identity(digests, d["parameter"]):
        bad.append("claims.identity is not the identity of the stored plants and the "
                   "parameter's name, unit, nominal and scale")
    if d["target"] is not None and not (d["target"] > 0 and d["gamma_hi"] <= d["target"]):
        bad.append(f"gamma_hi = {d['gamma_hi']!r} does not meet claims.target = "
                   f"{d['target']!r}")
    checks.append(("identity, requirement set and target", not bad))
    if bad:
        raise Rejected("inconsistent claims: " + "; ".join(bad))


def _check_plant_set(d: dict[str, Any], plants: Mapping[str, Any],
                     checks: list[tuple[str, bool]]) -> None:
    """The certificate is about the user's channel plants (``plants``: name -> (normalized
    blocks with signal names, k, parameter)), block by block after the physical rounding."""
    names = [ch["name"] for ch in d["channels"]]
    missing = [n for n in names if n not in plants]
    extra = [n for n in plants if n not in names]
    if missing or extra:
        checks.append(("plant set", False))
        raise Rejected(f"the plant file does not hold the certificate's channels: missing "
                       f"{missing}, extra {extra}")
    par = d["parameter"]
    for ch in d["channels"]:
        blocks, k, upar = plants[ch["name"]]
        where = f"the plant file's channel {ch['name']!r}"
        diff = [key for key in ("name", "unit", "nominal", "scale") if upar[key] != par[key]]
        if diff:
            checks.append(("plant set", False))
            raise Rejected(f"{where}: its parameter differs from the certificate's in {diff} "
                           f"({[upar[x] for x in diff]!r} vs {[par[x] for x in diff]!r})")
        if k != ch["k"]:
            raise Rejected(f"{where}: parameter channel of size {k}, the certificate's "
                           f"{ch['k']}")
        try:
            phys = rx.physical_lfr(blocks, k, par["nominal"], par["scale"])
        except (ZeroDivisionError, ValueError) as exc:
            raise Rejected(f"{where}: no LFR in physical units ({exc})") from exc
        for key in PLANT_KEYS:
            if phys[key].shape != ch["plant"][key].shape or \
                    not np.array_equal(phys[key], ch["plant"][key]):
                checks.append(("plant set", False))
                raise Rejected(f"{where}: block {key} differs from the certificate's plant "
                               "(in physical units)")
        for key in ("w", "u", "z", "y"):
            if tuple(blocks[key]) != tuple(ch["plant"][key]):
                checks.append(("plant set", False))
                raise Rejected(f"{where}: signal names {key} = {list(blocks[key])} differ "
                               f"from the certificate's {list(ch['plant'][key])}")
    checks.append(("plant set: the certificate is about the given channel plants", True))


def _check_claims(doc: dict[str, Any], d: dict[str, Any], checks: list[tuple[str, bool]]
                  ) -> None:
    """The claimed flags, interval and bounds are consistent; the inequality text is proven."""
    certified, stable = d["claims"]["certified"], d["claims"]["stable"]
    d_lo, d_hi, lo, hi = d["delta_lo"], d["delta_hi"], d["gamma_lo"], d["gamma_hi"]
    if not (certified is True and stable is True and -1.0 <= d_lo <= d_hi <= 1.0
            and 0.0 <= lo <= hi):
        checks.append(("claims consistent", False))
        raise Rejected(f"inconsistent claims: certified={certified!r}, stable={stable!r},"
                       f" delta in [{d_lo!r}, {d_hi!r}] (must lie in [-1, 1]), gamma_lo="
                       f"{lo!r}, gamma_hi={hi!r}")
    dscaled_only = all(p["method"] == "d-scaling" for ch in d["channels"]
                       for p in ch["pieces"])
    if doc["inequality"] != fmt.ROBUST_INEQUALITY and not (
            dscaled_only and doc["inequality"] == fmt.ROBUST_INEQUALITY_DSCALING):
        checks.append(("claims consistent", False))
        raise Rejected("the stated inequality is not the one that is proven")
    checks.append(("claims consistent", True))


def _check_loop(ch: dict[str, Any], K: dict[str, Any], par: dict[str, Any],
                checks: list[tuple[str, bool]]):
    """2. the loops: the channel's exact closed loop from its plant and the controller, in
    the normalized ``delta`` of the file's nominal and scale."""
    name, plant = ch["name"], ch["plant"]
    try:
        M = rx.normalized_loop(exact.closed_loop_exact(plant, widened(K, plant)), ch["k"],
                               par["nominal"], par["scale"])
    except ZeroDivisionError as exc:
        raise Rejected(f"channel {name}: the plant/controller loop is not well "
                       f"posed at {par['name']} = nominal") from exc
    checks.append((f"{name}: closed loop derived from plant, controller, nominal and scale",
                   True))
    return M


def _check_covering(ch: dict[str, Any], d_lo: float, d_hi: float,
                    checks: list[tuple[str, bool]]) -> None:
    """3. the covering: the channel's pieces tile ``[delta_lo, delta_hi]`` contiguously."""
    name = ch["name"]
    ends = [(p["lo"], p["hi"]) for p in ch["pieces"]]
    covers = (ends[0][0] == d_lo and ends[-1][1] == d_hi
              and all(a <= b for a, b in ends)
              and all(ends[i][1] == ends[i + 1][0] for i in range(len(ends) - 1)))
    checks.append((f"{name}: pieces cover [{d_lo!r}, {d_hi!r}]", covers))
    if not covers:
        raise Rejected(f"channel {name}: the pieces {ends} do not cover the claimed "
                       f"interval [{d_lo!r}, {d_hi!r}] contiguously")


def _check_piece(name: str, i: int, p: dict[str, Any], M, k: int, prec: int,
                 checks: list[tuple[str, bool]]) -> float:
    """4. the upper bound on one piece, by its method; returns the piece's proven gamma."""
    g = p["gamma"]
    if p["method"] == "d-scaling":
        if not (g > 0 and np.all(p["scaling"] > 0)):
            raise Rejected(f"channel {name} piece {i}: gamma and the scalings "
                           "must be positive")
    else:
        poles, order, X, y = p["multiplier"]
        if not (g > 0 and all(v > 0 for v in poles)):
            raise Rejected(f"channel {name} piece {i}: gamma and the basis poles "
                           "must be positive")
        if not np.array_equal(X, X.T):
            raise Rejected(f"channel {name} piece {i}: X is not exactly symmetric")
    terms = p["terms"]
    P = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
    sym = (np.array_equal(P, P.T) if isinstance(P, np.ndarray)
           else P == P.transpose())
    if not sym:
        raise Rejected(f"channel {name} piece {i}: P is not exactly symmetric")
    try:
        if p["method"] == "d-scaling":
            data = rx.scaled_system(M, k, p["lo"], p["hi"], list(p["scaling"]), g)
            pos, neg = _proves(data, P, prec, p["G"])
        else:
            pos, neg = _proves_multiplier(M, k, (p["lo"], p["hi"]), p["multiplier"],
                                          g, P, prec, p["G"])
    except ZeroDivisionError as exc:
        raise Rejected(f"channel {name} piece {i}: loop not well posed at the "
                       "piece centre") from exc
    except ValueError as exc:
        raise Rejected(f"channel {name} piece {i}: {exc}") from exc
    checks.append((f"{name}: piece {i} [{p['lo']!r}, {p['hi']!r}] "
                   f"gamma <= {g!r}", pos and neg))
    if not (pos and neg):
        why = "P > 0 not proven" if not pos else "inequality not proven"
        raise Rejected(f"channel {name} piece {i}: the robust bounded-real "
                       f"inequality is not proven ({why})")
    return g


def _check_sample(name: str, i: int, s: dict[str, Any], M, k: int, d_lo: float, d_hi: float,
                  prec: int, checks: list[tuple[str, bool]]) -> float:
    """5. the lower bound at one sample of the interval; returns the proven gamma."""
    dl, g_s, omega, v = s["delta"], s["gamma"], s["omega"], s["v"]
    if not d_lo <= dl <= d_hi:
        raise Rejected(f"channel {name}: lower-bound sample delta = {dl!r} is "
                       "outside the interval")
    if not np.any(v) or omega < 0:
        raise Rejected(f"channel {name}: lower-bound sample {i} needs a nonzero v "
                       "and omega >= 0")
    ball = exact.gain_lower_bound(*rx.closed_at(M, k, dl), omega, v, prec=prec)
    with exact.working_precision(prec):
        below = bool(arb(exact.to_fmpq(g_s)) <= ball)
    checks.append((f"{name}: ||T({dl!r})|| >= {g_s!r}", below))
    if not below:
        raise Rejected(f"channel {name}: lower bound {g_s!r} at delta = {dl!r} is "
                       "not proven")
    return g_s


def _check_channel(ch: dict[str, Any], d: dict[str, Any], prec: int,
                   checks: list[tuple[str, bool]]) -> tuple[float, float]:
    """Checks 2-5 on one channel; returns its proven ``(gamma_hi, gamma_lo)``."""
    name, k = ch["name"], ch["k"]
    d_lo, d_hi = d["delta_lo"], d["delta_hi"]
    M = _check_loop(ch, d["controller"], d["parameter"], checks)
    _check_covering(ch, d_lo, d_hi, checks)
    chan_max = 0.0
    for i, p in enumerate(ch["pieces"]):
        chan_max = max(chan_max, _check_piece(name, i, p, M, k, prec, checks))
    chan_lower = 0.0
    for i, s in enumerate(ch["samples"]):
        chan_lower = max(chan_lower, _check_sample(name, i, s, M, k, d_lo, d_hi, prec, checks))
    if ch["gamma_hi"] != chan_max or ch["gamma_lo"] != chan_lower:
        checks.append((f"{name}: channel bounds = proven bounds", False))
        raise Rejected(f"channel {name}: stated gamma_hi = {ch['gamma_hi']!r} and "
                       f"gamma_lo = {ch['gamma_lo']!r} are not its proven "
                       f"{chan_max!r} (largest piece) and {chan_lower!r} (largest "
                       "sample)")
    return chan_max, chan_lower


def verify_robust_document(doc: dict[str, Any], *, plants: Mapping[str, Any] | None = None,
                           prec: int = exact.DEFAULT_PREC) -> VerificationReport:
    """Verify a parsed robust certificate (module docstring).

    Parameters
    ----------
    doc : dict
        The parsed certificate.
    plants : mapping, optional
        The user's channel plants: channel name -> ``(blocks, k, parameter)`` with the
        normalized HIFOO blocks and signal names of the plant (parameter channel first in
        ``w`` and ``z``), its size ``k`` and the parameter's ``name``, ``unit``, ``nominal``
        and ``scale``. The certificate must be about exactly these plants (else rejected).
    prec : int
        Ball-arithmetic precision (bits).

    Returns
    -------
    VerificationReport

    Raises
    ------
    UnreadableCertificate
        When the document is not a well-formed robust certificate (checked before the
        digest), or is of the first format.
    """
    t0 = time.perf_counter()
    checks: list[tuple[str, bool]] = []
    if isinstance(doc, dict) and doc.get("format") == fmt.ROBUST_FORMAT_V1:
        raise fmt.UnreadableCertificate(
            f"format {fmt.ROBUST_FORMAT_V1!r} is no longer read (its parameter nominal and "
            f"scale were bound to no proof); re-issue the certificate as {ROBUST_FORMAT!r}")
    check_format(doc, ROBUST_FORMAT)
    d = _decode(doc)
    lo, hi, stable = d["gamma_lo"], d["gamma_hi"], d["claims"]["stable"]
    try:
        check_digest(doc, checks)
        _check_claims(doc, d, checks)
        _check_about(d, checks)
        if plants is not None:
            _check_plant_set(d, plants, checks)
        piece_max, lower_max = 0.0, 0.0
        for ch in d["channels"]:
            chan_max, chan_lower = _check_channel(ch, d, prec, checks)
            piece_max, lower_max = max(piece_max, chan_max), max(lower_max, chan_lower)
        bad = _claims_agree(d, piece_max, lower_max)
        checks.append(("claimed bounds = proven bounds", not bad))
        if bad:
            raise Rejected("inconsistent claims: " + "; ".join(bad))
    except Rejected as exc:
        return VerificationReport(False, str(exc), tuple(checks), lo, hi,
                                  stable if isinstance(stable, bool) else None,
                                  time.perf_counter() - t0)
    summary = _verdict(d, lo, hi)
    return VerificationReport(True, summary, tuple(checks), lo, hi, True,
                              time.perf_counter() - t0)


def _verdict(d: dict[str, Any], lo: float, hi: float) -> str:
    """The verified sentence, from checked data only (module docstring)."""
    par, d_lo, d_hi = d["parameter"], d["delta_lo"], d["delta_hi"]
    n_pieces = sum(len(ch["pieces"]) for ch in d["channels"])
    v_lo, v_hi = rx.physical_interval(par["nominal"], par["scale"], d_lo, d_hi)
    limits = [n for n in d["requirements"] if n in set(d["limits"])]
    chans = ", ".join(d["requirements"]) + (f" (hard limits: {', '.join(limits)})"
                                            if limits else "")
    target = "" if d["target"] is None else f", meeting the target {d['target']!r}"
    return (f"verified: for every {par['name']} in [{v_lo!r}, {v_hi!r}] {par['unit']} the "
            f"closed loops of the {len(d['channels'])} channels {chans} (plant set "
            f"{d['identity'][:IDENTITY_PREFIX]}) are stable and {lo!r} <= max_j sup "
            f"||T_j||_inf <= {hi!r}{target} ({n_pieces} pieces)")


def verify_robust_file(path: str | Path, *, plants: Mapping[str, Any] | None = None,
                       prec: int = exact.DEFAULT_PREC) -> VerificationReport:
    """Read and verify a robust certificate file (``plants``: see
    :func:`verify_robust_document`)."""
    return verify_robust_document(fmt.load(path, (ROBUST_FORMAT, fmt.ROBUST_FORMAT_V1)),
                                  plants=plants, prec=prec)
