"""The JSON certificate format ``lmi_codesign.certificate/1``: exact encodings and the digest.

A certificate is one JSON object::

    {
      "format": "lmi_codesign.certificate/1",
      "claims": {"certified": true, "stable": true, "gamma_lo": F, "gamma_hi": F,
                 "peak_frequency": F, "gamma_lo_decimal": 1.23, "gamma_hi_decimal": 1.23},
      "plant": {"A": M, "B1": M, "B2": M, "C1": M, "C2": M, "D11": M, "D12": M, "D21": M,
                "D22": M, "w": [...], "u": [...], "z": [...], "y": [...], "name": "..."} | null,
      "controller": {"a": M, "b": M, "c": M, "d": M, "inputs": [...], "outputs": [...],
                     "name": "..."} | null,
      "closed_loop": {"A": Q, "B": Q, "C": Q, "D": Q, "inputs": [...], "outputs": [...]},
      "upper_bound": {"gamma": F, "P_terms": [M, ...], "inequality": "...", "method": "...",
                      "congruence": M (optional)},
      "lower_bound": {"gamma": F, "omega": F, "v_real": [F, ...], "v_imag": [F, ...]},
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
* The ``*_decimal`` numbers and ``metadata`` are informational; the verifier checks only the
  exact fields (but the digest covers everything).

The digest is the SHA-256 of the canonical JSON (``sort_keys``, separators ``,`` and ``:``,
ASCII) of the whole object without its ``digest`` member. It detects any edit after issue
(integrity); it is not a signature -- soundness comes from re-checking the claims.

Loading uses :func:`json.loads` only (no code is evaluated); NaN/Infinity literals, non-canonical
numbers and malformed shapes make a document *unreadable*.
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

from ..errors import InputFormatError

__all__ = [
    "FORMAT", "ROBUST_FORMAT", "UnreadableCertificate", "encode_float", "decode_float", "encode_matrix",
    "decode_matrix", "encode_vector", "encode_rational_matrix", "decode_rational_matrix", "decode_names",
    "canonical_bytes", "compute_digest", "seal", "digest_matches", "loads", "load",
]

#: Format identifier written in every certificate.
FORMAT = "lmi_codesign.certificate/1"
#: Format of the robust (parameter-interval) certificates, checked by :mod:`.verify_robust`.
ROBUST_FORMAT = "lmi_codesign.robust-certificate/1"

_HEX = re.compile(r"^-?0x[01]\.[0-9a-f]+p[+-][0-9]+$")
_RAT = re.compile(r"^-?[0-9]+(/[0-9]+)?$")
_MAX_ENTRIES = 10_000_000


class UnreadableCertificate(InputFormatError):
    """The document is not a readable certificate (not JSON, wrong schema, malformed data)."""


# ---------------------------------------------------------------------- numbers
def encode_float(x: float) -> str:
    """Exact text of a float (``float.hex``; ``"inf"``/``"-inf"`` for infinities)."""
    x = float(x)
    if math.isnan(x):
        raise ValueError("encode_float: NaN cannot be encoded")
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


# ---------------------------------------------------------------------- matrices
def encode_matrix(a: np.ndarray) -> dict[str, Any]:
    """Exact encoding of a float matrix."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"encode_matrix: expected a 2-D array, found shape {arr.shape}")
    return {"rows": int(arr.shape[0]), "cols": int(arr.shape[1]),
            "hex": [encode_float(x) for x in arr.reshape(-1)]}


def _shape(d: Any, key: str, where: str) -> tuple[int, int, list]:
    if not isinstance(d, dict) or set(d) != {"rows", "cols", key}:
        raise UnreadableCertificate(f"{where}: expected an object with exactly 'rows', 'cols' "
                                    f"and '{key}', found {type(d).__name__}"
                                    + (f" with keys {sorted(d)}" if isinstance(d, dict) else ""))
    r, c, data = d["rows"], d["cols"], d[key]
    if not (isinstance(r, int) and isinstance(c, int) and not isinstance(r, bool)
            and not isinstance(c, bool) and r >= 0 and c >= 0 and r * c <= _MAX_ENTRIES):
        raise UnreadableCertificate(f"{where}: expected non-negative integer rows/cols, found "
                                    f"{r!r} x {c!r}")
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
            if den and int(den) == 0:
                raise ValueError("zero denominator")
            q = fmpq(int(num), int(den)) if den else fmpq(int(num))
        except ValueError as exc:  # also Python's limit on the digits of an int
            raise UnreadableCertificate(f"{where}[{k}]: cannot read {s[:40]!r} ({exc})") from exc
        if str(q) != s:
            raise UnreadableCertificate(f"{where}[{k}]: {s!r} is not a rational in lowest terms "
                                        f"with a positive denominator")
        entries.append(q)
    return fmpq_mat(r, c, entries)


def decode_names(v: Any, count: int, where: str) -> tuple[str, ...]:
    """A list of ``count`` distinct strings."""
    if (not isinstance(v, list) or len(v) != count or not all(isinstance(x, str) for x in v)
            or len(set(v)) != len(v)):
        raise UnreadableCertificate(f"{where}: expected a list of {count} distinct names, found "
                                    f"{v!r}")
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


def digest_matches(doc: dict[str, Any]) -> bool:
    """True when the stored SHA-256 digest equals the recomputed one."""
    dg = doc.get("digest")
    if not isinstance(dg, dict) or dg.get("algorithm") != "sha256":
        return False
    return dg.get("value") == compute_digest(doc)


# ---------------------------------------------------------------------- loading
def _no_constants(name: str) -> Any:
    raise ValueError(f"the JSON literal {name} is not allowed in a certificate")


def loads(text: str, where: str = "certificate",
          formats: Sequence[str] = (FORMAT,)) -> dict[str, Any]:
    """Parse certificate text (JSON only; NaN/Infinity literals rejected).

    ``formats`` lists the accepted format identifiers (the ``format`` member).
    """
    try:
        doc = json.loads(text, parse_constant=_no_constants)
    except (ValueError, RecursionError) as exc:
        raise UnreadableCertificate(f"{where}: not valid JSON ({exc})") from exc
    if not isinstance(doc, dict):
        raise UnreadableCertificate(f"{where}: expected a JSON object, found "
                                    f"{type(doc).__name__}")
    if doc.get("format") not in tuple(formats):
        expected = " or ".join(repr(f) for f in formats)
        raise UnreadableCertificate(f"{where}: expected format {expected}, found "
                                    f"{doc.get('format')!r}")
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
