"""What the two full-order verifiers share (:mod:`.verify`, :mod:`.verify_riccati`): the
result type, the exponent reader and the comparison with a caller's plant. Standard library,
flint-free; no solver."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .. import format as fmt
from ..limits.verify import plant_difference
from ..verify_data import Rejected, plant_digest

__all__ = ["MAX_EXPONENT", "FullOrderVerification", "exponent", "check_given_plant"]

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
