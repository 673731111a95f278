"""What the two full-order verifiers share (:mod:`.verify`, :mod:`.verify_riccati`): the
result type, the exponent reader and the comparison with a caller's plant. Standard library,
flint-free; no solver."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .. import format as fmt
from ..limits.verify import plant_difference
from ..verify_data import Rejected, get_field, plant_data, plant_digest

__all__ = ["MAX_EXPONENT", "FullOrderVerification", "exponent", "check_given_plant",
           "read_members", "verdict"]

#: Largest absolute power-of-two exponent a proof may use (keeps the exact data bounded).
MAX_EXPONENT = 1000


@dataclass(frozen=True)
class FullOrderVerification:
    """Outcome of verifying a full-order certificate.

    Attributes
    ----------
    verified : bool
    reason : str
    checks : tuple of (str, bool)
    gamma_lo : float or None
    mode : str or None
    time_s : float
    """

    verified: bool
    reason: str
    checks: tuple[tuple[str, bool], ...]
    gamma_lo: float | None = None
    mode: str | None = None
    time_s: float = 0.0


def exponent(v: Any, where: str) -> int:
    if not (isinstance(v, int) and not isinstance(v, bool) and abs(v) <= MAX_EXPONENT):
        raise fmt.UnreadableCertificate(f"{where}: expected an integer in [-{MAX_EXPONENT}, "
                                        f"{MAX_EXPONENT}], found {v!r}")
    return v


def check_given_plant(plant: dict, given: Mapping[str, Any] | None,
                       checks: list[tuple[str, bool]]) -> None:
    """The stored plant is the caller's, bit for bit (when one is given)."""
    if given is None:
        return
    diff = plant_difference(plant, given)
    checks.append(("plant equals the given plant", diff is None))
    if diff:
        raise Rejected(f"the certificate is about another plant (sha256 "
                       f"{plant_digest(plant)[:16]}..., the file's {plant_digest(given)[:16]}"
                       f"...): {diff}")


def read_members(doc: dict[str, Any], members: set, claim_keys: set, proof_keys: set
                 ) -> tuple[dict, float, dict, dict, dict]:
    """The parts both full-order formats share, read under the strict rules:
    ``(claims, gamma, plant, proof, scaling)``, ``scaling`` the exponents ``e``, ``a``, ``b``
    of the power-of-two scaling. ``UnreadableCertificate`` for any member that is missing,
    extra or of the wrong type."""
    if set(doc) != members:
        raise fmt.UnreadableCertificate(f"certificate: expected exactly the members "
                                        f"{sorted(members)}, found {sorted(doc)}")
    claims = get_field(doc, "claims", "certificate")
    if not isinstance(claims, dict) or set(claims) != claim_keys:
        raise fmt.UnreadableCertificate(f"claims: expected exactly {sorted(claim_keys)}")
    gamma = fmt.decode_float(claims["gamma_lo_any_controller"], "claims.gamma_lo_any_controller")
    plant = plant_data(doc)
    if plant is None:
        raise fmt.UnreadableCertificate("plant: a full-order certificate must hold its plant")
    if not isinstance(claims["plant_digest"], str):
        raise fmt.UnreadableCertificate("claims.plant_digest: expected a string of 64 hex "
                                        f"digits, found {claims['plant_digest']!r}")
    proof = get_field(doc, "proof", "certificate")
    if not isinstance(proof, dict) or set(proof) != proof_keys:
        raise fmt.UnreadableCertificate(f"proof: expected exactly {sorted(proof_keys)}")
    n = plant["A"].shape[0]
    e = proof["state_exponents"]
    if not isinstance(e, list) or len(e) != n:
        raise fmt.UnreadableCertificate(f"proof.state_exponents: expected {n} integers")
    scaling = {"e": [exponent(x, f"proof.state_exponents[{i}]") for i, x in enumerate(e)],
               "a": exponent(proof["w_exponent"], "proof.w_exponent"),
               "b": exponent(proof["z_exponent"], "proof.z_exponent")}
    return claims, gamma, plant, proof, scaling


def verdict(doc: dict[str, Any], claims: dict, gamma: float, how: str) -> str:
    """The sentence of a verified full-order certificate (``how``: the proof, in words)."""
    name = doc["plant"].get("name", "") if isinstance(doc["plant"], dict) else ""
    return (f"verified: plant {name or '(unnamed)'} [sha256 {claims['plant_digest'][:16]}...]: "
            f"every stabilizing controller of any order has ||T_zw||_inf >= {gamma!r} ({how})")
