"""Short human-readable summaries of certification results (used by the CLI)."""

from __future__ import annotations

import math

from .bounds import GammaBound
from .certificate import Certificate

__all__ = ["summary"]


def _num(x: float | None) -> str:
    if x is None:
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:.10g}"


def summary(result: GammaBound | Certificate, certificate_path: str | None = None) -> str:
    """A few lines: interval, tightness, peak frequency, stability, method and time.

    Parameters
    ----------
    result : GammaBound or Certificate
    certificate_path : str, optional
        Where the certificate was written (shown on the last line).
    """
    b = result.bound if isinstance(result, Certificate) else result
    name = result.name if isinstance(result, Certificate) else ""
    lines = [f"closed loop {name}".rstrip() + ":"]
    if b.certified:
        tight = b.tightness
        lines.append(f"  certified   {_num(b.gamma_lo)} <= ||T||_inf <= {_num(b.gamma_hi)}"
                     + (f"   (gamma_hi/gamma_lo - 1 = {tight:.2e})" if tight is not None else ""))
    else:
        lines.append(f"  NOT certified: {b.reason}")
        if b.gamma_lo is not None:
            lines.append(f"  proven lower bound  ||T||_inf >= {_num(b.gamma_lo)}")
    if b.peak_frequency is not None and not math.isnan(b.peak_frequency):
        lines.append(f"  peak at     {_num(b.peak_frequency)} rad/s")
    stab = {True: "yes", False: "NO", None: "unknown"}[b.stable]
    lines.append(f"  stable      {stab} ({b.stability_proof})")
    lines.append(f"  method      {b.method}, {b.attempts} candidate(s) checked, {b.time_s:.3f} s")
    if b.certified and b.reason != "certified":
        lines.append(f"  note        {b.reason}")
    if certificate_path:
        lines.append(f"  certificate {certificate_path}")
    return "\n".join(lines)
