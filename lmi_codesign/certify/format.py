"""The JSON certificate format ``lmi_codesign.certificate/1``: exact encodings and the digest.

A certificate is one JSON object::

    {
      "format": "lmi_codesign.certificate/1",
      "name": "...",
      "claims": {"certified": true, "stable": true, "gamma_lo": F, "gamma_hi": F,
                 "peak_frequency": F, "gamma_lo_decimal": "1.23", "gamma_hi_decimal": "1.23"},
      "plant": {"A": M, "B1": M, "B2": M, "C1": M, "C2": M, "D11": M, "D12": M, "D21": M,
                "D22": M, "w": [...], "u": [...], "z": [...], "y": [...], "name": "..."} | null,
      "controller": {"a": M, "b": M, "c": M, "d": M, "inputs": [...], "outputs": [...],
                     "name": "..."} | null,
      "closed_loop": {"A": Q, "B": Q, "C": Q, "D": Q, "inputs": [...], "outputs": [...]},
      "upper_bound": {"gamma": F, "P_terms": [M, ...], "inequality": "...", "method": "...",
                      "congruence": M (optional)},
      "lower_bound": {"gamma": F, "omega": F, "v_real": [F, ...], "v_imag": [F, ...],
                      "statement": "..."},
      "metadata": {...},
      "digest": {"algorithm": "sha256", "value": "<64 hex digits>"}
    }

* ``F`` is a float64 written as :meth:`float.hex` (exact; for example ``"0x1.8p+1"`` = 3), or
  ``"inf"`` where infinity is meaningful (a peak at infinite frequency).
* ``M`` is a float matrix ``{"rows": r, "cols": c, "hex": [r*c entries, row-major]}``.
* ``Q`` is an exact rational matrix ``{"rows": r, "cols": c, "rational": ["p/q" or "p", ...]}``
  in lowest terms (the closed loop of float data is rational, not always a float).
* ``P = sum(P_terms)`` exactly (one term unless Newton refinement or a transformed
  realization was used).
* ``congruence`` (optional, ``n x n``): a float matrix ``G`` with which the definiteness tests are
  preconditioned (``G^T P G > 0`` and ``diag(G, I)^T M diag(G, I) < 0`` are proven, equivalent
  to ``P > 0`` and ``M < 0`` for *any* ``G``). It is a hint, not a claim; files without it are
  verified exactly as before.
* Every member is either checked by the verifier against the proven data or outside the claims
  (``name`` labels, ``metadata``, ``upper_bound.method``): the ``*_decimal`` numbers must be
  the :func:`decimal` rendering of the proven hex values, ``claims.peak_frequency`` the lower
  bound's ``omega``, the closed-loop signal names the plant's ``w`` and ``z``, the two
  statement texts the ones below (:data:`BRL_INEQUALITY`, :data:`LOWER_STATEMENT`), and
  ``metadata.tightness`` / ``metadata.method`` the values the proven data give. Members other
  than the ones above make a document unreadable. The documentation page *Certificates*
  tables every member.

The digest is the SHA-256 of the canonical JSON (``sort_keys``, separators ``,`` and ``:``,
ASCII) of the whole object without its ``digest`` member. It detects any edit after issue
(integrity); it is not a signature -- soundness comes from re-checking the claims.

Loading uses :func:`lmi_codesign.strictread.loads_json` (JSON only, no code is evaluated;
duplicate keys, NaN/Infinity literals and excessive nesting refused); non-canonical numbers,
malformed shapes, unknown or missing members and a missing or malformed ``digest`` member make a
document *unreadable* (command-line exit code 2). A readable document whose digest does not
match is *modified after issue*, and one whose claims are not proven is *rejected* (exit 1).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from flint import fmpq, fmpq_mat

from .. import strictread
from ..errors import InputFormatError, InternalError

__all__ = [
    "FORMAT", "ROBUST_FORMAT", "ROBUST_FORMAT_V1", "BRL_INEQUALITY", "LOWER_STATEMENT",
    "ROBUST_STATEMENT",
    "ROBUST_INEQUALITY", "ROBUST_INEQUALITY_DSCALING", "UnreadableCertificate", "encode_float",
    "decode_float", "decimal",
    "encode_matrix", "decode_matrix", "encode_vector", "encode_rational_matrix",
    "decode_rational_matrix", "decode_names", "decode_label", "members", "canonical_bytes",
    "compute_digest", "seal", "check_digest_member", "digest_matches", "loads", "load",
]

#: Format identifier written in every certificate.
FORMAT = "lmi_codesign.certificate/1"
#: Format of the robust (parameter-interval) certificates, checked by
#: :mod:`.robust.verify`.
ROBUST_FORMAT = "lmi_codesign.robust-certificate/2"
#: The first robust format: its parameter nominal and scale were bound to no proof, so its
#: files are no longer read (unreadable, with the advice to re-issue them).
ROBUST_FORMAT_V1 = "lmi_codesign.robust-certificate/1"

#: The inequality proven by ``upper_bound.P_terms`` (text stored in every certificate and
#: checked by the verifier: a file cannot state another inequality than the one proven).
BRL_INEQUALITY = ("P > 0 and [[A'P + P A + C'C, P B + C'D], [B'P + D'C, D'D - gamma^2 I]] < 0 "
                  "(gamma-scaled bounded-real lemma; implies A Hurwitz and ||G||_inf <= gamma)")
#: The statement of the lower bound (stored and checked like :data:`BRL_INEQUALITY`).
LOWER_STATEMENT = "gamma_lo <= ||G(j omega) v|| / ||v|| <= ||G||_inf"
#: The claim of a robust certificate (stored and checked).
ROBUST_STATEMENT = ("for every parameter value p = nominal + scale * delta, delta in "
                    "[delta_lo, delta_hi], each channel plant closed by w_delta = p z_delta "
                    "(physical units) and the controller is stable and every channel norm is "
                    "<= gamma_hi; gamma_lo <= the largest channel norm at some p in the "
                    "interval")
#: The inequality of each piece of a robust certificate (stored and checked). Its text is part
#: of the format and frozen: it names the exact module by its name when the format was fixed
#: (now :mod:`.robust.exact`); another text would reject every issued file.
ROBUST_INEQUALITY = ("per piece: d-scaling: P > 0 and BRL(scaled_system(piece), P, 1) < 0; "
                     "dg-multiplier: X > 0, P_0 > 0 and L(P; X, Y, gamma) < 0 "
                     "(lmi_codesign.certify.robust_exact)")
#: The text of files written before the D-G multiplier pieces (D-scaled pieces only); still
#: accepted for files whose pieces are all D-scaled.
ROBUST_INEQUALITY_DSCALING = ("robust bounded-real: P > 0 and BRL(scaled_system(piece), P, 1) "
                              "< 0 (lmi_codesign.certify.robust_exact)")

_HEX = re.compile(r"^-?0x[01]\.[0-9a-f]+p[+-][0-9]+$")
_DIGEST = re.compile(r"^[0-9a-f]{64}$")
_RAT = re.compile(r"^-?[0-9]+(/[0-9]+)?$")
_MAX_ENTRIES = 10_000_000


class UnreadableCertificate(InputFormatError):
    """The document is not a readable certificate (not JSON, wrong schema, malformed data)."""


# ---------------------------------------------------------------------- numbers
def encode_float(x: float) -> str:
    """Exact text of a float (``float.hex``; ``"inf"``/``"-inf"`` for infinities)."""
    x = float(x)
    if math.isnan(x):
        raise InternalError("encode_float: NaN cannot be encoded")
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x.hex()


def decode_float(s: Any, where: str, allow_inf: bool = False) -> float:
    """Parse an exact float written by :func:`encode_float` (canonical form only)."""
    if allow_inf and s in ("inf", "-inf"):
        return math.inf if s == "inf" else -math.inf
    if not isinstance(s, str) or not _HEX.match(s):
        raise UnreadableCertificate(f"{where}: expected a float in hex notation such as "
                                    f"'0x1.8p+1', found {s!r}")
    x = float.fromhex(s)
    if x.hex() != s or not math.isfinite(x):
        raise UnreadableCertificate(f"{where}: {s!r} is not the canonical hex form of a finite "
                                    f"float (expected {x.hex()!r})")
    return x


def decimal(x: float) -> str:
    """The decimal rendering of a float written next to its hex form (``repr``: the shortest
    decimal that reads back as the same float; ``"inf"`` for infinity)."""
    return repr(float(x))


# ---------------------------------------------------------------------- members
def members(obj: Any, where: str, required: Sequence[str], optional: Sequence[str] = ()
            ) -> dict[str, Any]:
    """``obj`` as a JSON object with exactly these members (unknown or missing: unreadable)."""
    return strictread.check_keys(obj, where, required, optional, error=UnreadableCertificate)


def decode_label(v: Any, where: str) -> str:
    """A free-text label (a name): any string; it is not part of the claims."""
    if not isinstance(v, str):
        raise UnreadableCertificate(f"{where}: expected a string, found "
                                    f"{strictread.describe(v)}")
    return v


# ---------------------------------------------------------------------- matrices
def encode_matrix(a: np.ndarray) -> dict[str, Any]:
    """Exact encoding of a float matrix."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2:
        raise InternalError(f"encode_matrix: expected a 2-D array, found shape {arr.shape}")
    return {"rows": int(arr.shape[0]), "cols": int(arr.shape[1]),
            "hex": [encode_float(x) for x in arr.reshape(-1)]}


def _shape(d: Any, key: str, where: str) -> tuple[int, int, list]:
    members(d, where, ("rows", "cols", key))
    r = strictread.exact_int(d["rows"], f"{where}.rows", error=UnreadableCertificate)
    c = strictread.exact_int(d["cols"], f"{where}.cols", error=UnreadableCertificate)
    if not (isinstance(d["rows"], int) and isinstance(d["cols"], int)) or r * c > _MAX_ENTRIES:
        raise UnreadableCertificate(f"{where}: expected integer rows/cols with at most "
                                    f"{_MAX_ENTRIES} entries, found {d['rows']!r} x "
                                    f"{d['cols']!r}")
    data = d[key]
    if not isinstance(data, list) or len(data) != r * c:
        raise UnreadableCertificate(f"{where}: expected {r * c} entries for a {r}x{c} matrix, "
                                    f"found {len(data) if isinstance(data, list) else data!r}")
    return r, c, data


def decode_matrix(d: Any, where: str) -> np.ndarray:
    """Parse a float matrix written by :func:`encode_matrix`."""
    r, c, data = _shape(d, "hex", where)
    vals = [decode_float(s, f"{where}[{k // max(c, 1)},{k % max(c, 1)}]")
            for k, s in enumerate(data)]
    return np.array(vals, dtype=float).reshape(r, c)


def encode_rational_matrix(m: fmpq_mat) -> dict[str, Any]:
    """Exact encoding of a rational matrix (entries ``"p/q"`` in lowest terms, or ``"p"``)."""
    r, c = m.nrows(), m.ncols()
    return {"rows": r, "cols": c, "rational": [str(m[i, j]) for i in range(r) for j in range(c)]}


def decode_rational_matrix(d: Any, where: str) -> fmpq_mat:
    """Parse a rational matrix written by :func:`encode_rational_matrix`."""
    r, c, data = _shape(d, "rational", where)
    entries = []
    for k, s in enumerate(data):
        if not isinstance(s, str) or not _RAT.match(s):
            raise UnreadableCertificate(f"{where}[{k}]: expected a rational 'p/q' or integer "
                                        f"'p', found {s!r}")
        num, _, den = s.partition("/")
        try:
            n_, d_ = int(num), (int(den) if den else 1)
        except ValueError as exc:  # Python's limit on the digits of an int
            raise UnreadableCertificate(f"{where}[{k}]: cannot read {s[:40]!r} ({exc})") from exc
        if d_ == 0:
            raise UnreadableCertificate(f"{where}[{k}]: cannot read {s[:40]!r} (zero "
                                        "denominator)")
        q = fmpq(n_, d_)
        if str(q) != s:
            raise UnreadableCertificate(f"{where}[{k}]: {s!r} is not a rational in lowest terms "
                                        f"with a positive denominator")
        entries.append(q)
    return fmpq_mat(r, c, entries)


def decode_names(v: Any, count: int, where: str) -> tuple[str, ...]:
    """A list of ``count`` distinct strings."""
    if (not isinstance(v, list) or len(v) != count or not all(isinstance(x, str) for x in v)
            or len(set(v)) != len(v)):
        raise UnreadableCertificate(f"{where}: expected a list of {count} distinct names "
                                    f"(strings), found {strictread.describe(v)}")
    return tuple(v)


# ---------------------------------------------------------------------- digest
def canonical_bytes(doc: dict[str, Any]) -> bytes:
    """Canonical JSON of ``doc`` without its ``digest`` member."""
    body = {k: v for k, v in doc.items() if k != "digest"}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False).encode("ascii")


def compute_digest(doc: dict[str, Any]) -> str:
    """SHA-256 (hex) of :func:`canonical_bytes`."""
    return hashlib.sha256(canonical_bytes(doc)).hexdigest()


def seal(doc: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``doc`` with its ``digest`` member set."""
    out = {k: v for k, v in doc.items() if k != "digest"}
    out["digest"] = {"algorithm": "sha256", "value": compute_digest(out)}
    return out


def check_digest_member(doc: dict[str, Any], where: str = "certificate") -> str:
    """The stored digest value; a missing or malformed ``digest`` member is unreadable."""
    if "digest" not in doc:
        raise UnreadableCertificate(f"{where}: no 'digest' member (every certificate carries "
                                    "the SHA-256 of its content); not a certificate as issued")
    dg = members(doc["digest"], f"{where}.digest", ("algorithm", "value"))
    if dg["algorithm"] != "sha256" or not (isinstance(dg["value"], str)
                                           and _DIGEST.match(dg["value"])):
        raise UnreadableCertificate(f"{where}.digest: expected algorithm 'sha256' and 64 "
                                    f"lower-case hex digits, found {dg['algorithm']!r} and "
                                    f"{strictread.describe(dg['value'])}")
    return dg["value"]


def digest_matches(doc: dict[str, Any]) -> bool:
    """True when the stored SHA-256 digest equals the recomputed one."""
    dg = doc.get("digest")
    if not isinstance(dg, dict) or dg.get("algorithm") != "sha256":
        return False
    return dg.get("value") == compute_digest(doc)


# ---------------------------------------------------------------------- loading
def loads(text: str, where: str = "certificate",
          formats: Sequence[str] = (FORMAT,)) -> dict[str, Any]:
    """Parse certificate text under the strict reading rules (:mod:`lmi_codesign.strictread`).

    ``formats`` lists the accepted format identifiers (the ``format`` member). The result is
    a JSON object with a well-formed ``digest`` member; the members of the format itself are
    checked by its verifier.
    """
    doc = strictread.loads_json(text, where, error=UnreadableCertificate)
    if not isinstance(doc, dict):
        raise UnreadableCertificate(f"{where}: expected a JSON object, found "
                                    f"{type(doc).__name__}")
    if doc.get("format") not in tuple(formats):
        expected = " or ".join(repr(f) for f in formats)
        raise UnreadableCertificate(f"{where}: expected format {expected}, found "
                                    f"{doc.get('format')!r}")
    check_digest_member(doc, where)
    return doc


def load(path: str | Path, formats: Sequence[str] = (FORMAT,)) -> dict[str, Any]:
    """Read and parse a certificate file (``formats``: accepted format identifiers)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise UnreadableCertificate(f"{path}: cannot read ({exc})") from exc
    return loads(text, str(path), formats)


def encode_vector(v: Sequence[float]) -> list[str]:
    """Exact encoding of a float vector."""
    return [encode_float(x) for x in v]
