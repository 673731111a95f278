"""Reading the plant and controller members shared by the certificate verifiers.

:mod:`.verify` (closed-loop certificates), :mod:`.robust.verify` (robust certificates) and
:mod:`.limits.verify` (limit certificates, plant only) read the same ``plant`` and
``controller`` members; they use these functions, which depend only on numpy, python-flint
(through :mod:`.exact`) and the strict reader of :mod:`.format` -- the same trust boundary as
the verifiers themselves.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import exact
from . import format as fmt

__all__ = ["Rejected", "check_format", "check_digest", "get_field", "plant_data",
           "controller_data", "widened", "plant_digest", "lower_bound_claim_problems",
           "PLANT_KEYS", "PLANT_MEMBERS"]

#: The matrices of a plant member, and all its members.
PLANT_KEYS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")
PLANT_MEMBERS = PLANT_KEYS + ("w", "u", "z", "y")


class Rejected(Exception):
    """A certificate that was read but whose claims do not hold (the verifiers' verdict)."""


def check_format(doc: Any, expected: str) -> None:
    """The format identifier is ``expected`` and the digest member is well formed (else
    ``UnreadableCertificate``): the first check of every verifier."""
    if not isinstance(doc, dict) or doc.get("format") != expected:
        raise fmt.UnreadableCertificate(f"expected format {expected!r}, found "
                                        f"{doc.get('format') if isinstance(doc, dict) else doc!r}")
    fmt.check_digest_member(doc)


def check_digest(doc: dict[str, Any], checks: list[tuple[str, bool]]) -> None:
    """Integrity: the SHA-256 digest of the canonical document matches (recorded in ``checks``
    as ``"digest"``; else :class:`Rejected`)."""
    ok = fmt.digest_matches(doc)
    checks.append(("digest", ok))
    if not ok:
        raise Rejected("modified after issue: the SHA-256 digest does not match the content")


def get_field(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise fmt.UnreadableCertificate(f"{where}: missing field {key!r}")
    return d[key]


def plant_data(doc: dict, where: str = "plant") -> dict[str, Any] | None:
    p = get_field(doc, "plant", "certificate" if where == "plant" else where.rsplit(".", 1)[0])
    if p is None:
        return None
    fmt.members(p, where, PLANT_MEMBERS, ("name",))
    out: dict[str, Any] = {k: fmt.decode_matrix(p[k], f"{where}.{k}") for k in PLANT_KEYS}
    n = out["A"].shape[0]
    nw, nu = out["B1"].shape[1], out["B2"].shape[1]
    nz, ny = out["C1"].shape[0], out["C2"].shape[0]
    want = {"A": (n, n), "B1": (n, nw), "B2": (n, nu), "C1": (nz, n), "C2": (ny, n),
            "D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw), "D22": (ny, nu)}
    for k, shape in want.items():
        if out[k].shape != shape:
            raise fmt.UnreadableCertificate(f"{where}.{k}: expected shape {shape}, found "
                                            f"{out[k].shape}")
    for k, count in (("w", nw), ("u", nu), ("z", nz), ("y", ny)):
        out[k] = fmt.decode_names(p[k], count, f"{where}.{k}")
    if "name" in p:
        fmt.decode_label(p["name"], f"{where}.name")
    return out


def plant_digest(plant: Mapping[str, Any]) -> str:
    """The plant's identity: SHA-256 (hex) of its exact data.

    ``plant`` holds the nine blocks ``A .. D22`` (anything ``numpy.asarray`` reads as a float
    matrix) and the signal names ``w, u, z, y``; its ``name`` is not part of the identity. The
    digest is taken over the canonical JSON of the blocks' exact (hexadecimal) encodings and
    the names, so two plants have the same identity exactly when every entry is the same
    double and every signal has the same name in the same place. A certificate states the
    identity of the plant it is about, and ``lmi-codesign verify CERT --plant FILE`` compares
    it with the identity of the user's own plant file.
    """
    body: dict[str, Any] = {k: fmt.encode_matrix(np.asarray(plant[k], dtype=float))
                            for k in PLANT_KEYS}
    body.update({k: [str(x) for x in plant[k]] for k in ("w", "u", "z", "y")})
    return fmt.compute_digest(body)


def lower_bound_claim_problems(claims: Mapping[str, Any], gamma: float) -> list[str]:
    """What is wrong with the claims of a bound for every controller (limit and full-order
    certificates): ``certified`` must be true, ``gamma_lo_any_controller`` (decoded as
    ``gamma``) a positive number and ``gamma_lo_decimal`` exactly that number. Empty when all
    hold."""
    problems = []
    if claims["certified"] is not True:
        problems.append(f"certified is {claims['certified']!r}")
    if not (np.isfinite(gamma) and gamma > 0):
        problems.append(f"gamma_lo_any_controller = {gamma!r} is not a positive number")
    dec = claims["gamma_lo_decimal"]
    if not (isinstance(dec, float) and dec == gamma):
        problems.append(f"gamma_lo_decimal {dec!r} is not the proven value {gamma!r}")
    return problems


def controller_data(doc: dict) -> dict[str, Any] | None:
    k = get_field(doc, "controller", "certificate")
    if k is None:
        return None
    fmt.members(k, "controller", ("a", "b", "c", "d", "inputs", "outputs"), ("name",))
    out: dict[str, Any] = {x: fmt.decode_matrix(k[x], f"controller.{x}")
                           for x in ("a", "b", "c", "d")}
    nk, (nu, ny) = out["a"].shape[0], out["d"].shape
    want = {"a": (nk, nk), "b": (nk, ny), "c": (nu, nk), "d": (nu, ny)}
    for x, shape in want.items():
        if out[x].shape != shape:
            raise fmt.UnreadableCertificate(f"controller.{x}: expected shape {shape}, found "
                                            f"{out[x].shape}")
    out["inputs"] = fmt.decode_names(k["inputs"], ny, "controller.inputs")
    out["outputs"] = fmt.decode_names(k["outputs"], nu, "controller.outputs")
    if "name" in k:
        fmt.decode_label(k["name"], "controller.name")
    return out


def widened(k: Mapping[str, Any], plant: dict) -> tuple[np.ndarray, ...]:
    try:
        return exact.expand_controller(np.asarray(k["a"], float), np.asarray(k["b"], float),
                                       np.asarray(k["c"], float), np.asarray(k["d"], float),
                                       list(k["inputs"]), list(k["outputs"]), plant["y"],
                                       plant["u"])
    except ValueError as exc:
        raise Rejected(f"controller does not fit the plant: {exc}") from exc
