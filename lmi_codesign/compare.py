"""Certify designs from several tools on the same plant and compare them in one table.

A verification engineer brings controllers from MATLAB (``hinfstruct``/``systune``), HIFOO or
this package, each with the gamma its tool reported. :func:`compare` certifies every design on
the same plant (:func:`lmi_codesign.certify.certify_system` on the closed loop ``w -> z``) and
tells, for each one, whether the reported gamma lies inside the proven interval
``[gamma_lo, gamma_hi]``:

* ``agrees`` -- the reported value is inside the interval (up to the reported value's own
  rounding, ``report_rtol``);
* ``contradicted`` -- the certificate proves the report wrong: the reported gamma is below the
  proven lower bound, or the design claims a finite gamma but the loop is not stable;
* ``conservative`` -- the reported gamma is above the proven upper bound (the design is better
  than its tool said);
* ``unverified`` -- no upper bound could be proven (for example a loop that is not stable), or
  nothing was reported.

Design files (``.mat`` or ``.json``, read without evaluating code): HIFOO/ss fields ``a, b, c, d``
(a static gain may give ``d`` alone) or PID block values as MATLAB's ``getBlockValue`` gives them
(``Kp, Ki, Kd, Tf``), plus optional ``gamma`` (the reported value), ``tool``, ``inputs`` and
``outputs`` (signal names). See ``docs/compare.rst`` for the MATLAB ``save`` calls.

Each design is also placed in the certified bracket ``[L, U]`` of the best norm any controller
reaches (:class:`lmi_codesign.certify.fullorder.place.AnyControllerBracket`, when given): with
``D`` its certified ``gamma_hi``, its structure and its search cost at least
``cost_vs_U = D / U - 1`` (a controller reaching ``U`` exists) and at most
``gap_vs_L = D / L - 1`` (proven: its gap to the best possible). The float full-order optimum ``gamma_full`` may be shown next to them, labelled as an
estimate; it is never used as a bound.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .errors import InputFormatError
from .io import controller_from_dict, load_fields
from .jsonvalues import json_default
from .plants import Plant
from .systems import System
from .tolerances import REPORT_RTOL

__all__ = ["Design", "ComparisonRow", "Comparison", "compare", "read_design", "pid_controller"]


@dataclass(frozen=True, eq=False)
class Design:
    """One design to compare: a controller and what its tool reported."""

    tool: str
    controller: System
    reported_gamma: float | None = None
    source: str = ""


@dataclass(frozen=True)
class ComparisonRow:
    """The certified verdict on one design (see the module docstring for ``agreement``)."""

    tool: str
    source: str
    reported_gamma: float | None
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    stable: bool | None
    agreement: str
    relative_difference: float | None
    cost_vs_U: float | None
    gap_vs_L: float | None
    controller_states: int
    time_s: float

    @property
    def flagged(self) -> bool:
        """True when the certificate contradicts the reported gamma."""
        return self.agreement == "contradicted"


@dataclass(frozen=True)
class Comparison:
    """All rows, the plant name, the certified bracket of any controller and notes.

    ``any_controller`` is the bracket ``[L, U]`` the rows are placed in (None: not computed);
    ``gamma_full`` the float full-order optimum, an estimate shown for information only.
    """

    plant: str
    rows: tuple[ComparisonRow, ...]
    gamma_full: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    any_controller: Any = None

    def to_dict(self) -> dict[str, Any]:
        ac = self.any_controller
        return {"plant": self.plant,
                "any_controller": ac.to_dict() if ac is not None else
                {"lo": None, "hi": None, "lower_method": None, "upper_method": None},
                "gamma_full_float_estimate": self.gamma_full, "notes": list(self.notes),
                "rows": [dict(asdict(r), flagged=r.flagged) for r in self.rows]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, default=json_default)

    def to_csv(self) -> str:
        buf = io.StringIO()
        cols = list(ComparisonRow.__dataclass_fields__) + ["flagged"]
        writer = csv.DictWriter(buf, fieldnames=cols)
        writer.writeheader()
        for r in self.rows:
            writer.writerow(dict(asdict(r), flagged=r.flagged))
        return buf.getvalue()

    def table(self) -> str:
        """A fixed-width text table for the terminal."""
        head = (f"{'tool':<14} {'reported':>12} {'gamma_lo':>14} {'gamma_hi':>14} "
                f"{'agreement':<13} {'rel.diff':>9} {'stable':<7} {'D/U-1':>8} {'D/L-1':>8}"
                "  source")
        ac = self.any_controller
        lines = [f"plant {self.plant}   " + (ac.interval_text() if ac is not None else
                                              "any controller: not available")]
        if self.gamma_full is not None:
            below = ac is not None and ac.lo is not None and self.gamma_full < ac.lo
            lines.append(f"full-order optimum (float estimate, not a bound): "
                         f"{self.gamma_full:.6g}"
                         + (" -- below the proven L, so a relaxation's value that L supersedes"
                            if below else ""))
        lines += [head, "-" * len(head)]
        for r in self.rows:
            lines.append(
                f"{r.tool[:14]:<14} {_fmt(r.reported_gamma):>12} {_fmt(r.gamma_lo, 10):>14} "
                f"{_fmt(r.gamma_hi, 10):>14} {r.agreement + ('!' if r.flagged else ''):<13} "
                f"{_fmt(r.relative_difference, 3):>9} {str(r.stable):<7} "
                f"{_fmt(r.cost_vs_U, 3):>8} {_fmt(r.gap_vs_L, 3):>8}  {r.source}")
        if ac is not None:
            lines += [f"{r.tool}: {ac.design_text(r.gamma_hi)}" for r in self.rows]
        lines += list(self.notes)
        return "\n".join(lines)


def _fmt(x: float | None, digits: int = 6) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


def pid_controller(Kp: float, Ki: float = 0.0, Kd: float = 0.0, Tf: float = 0.0, *,
                   inputs: Sequence[str], outputs: Sequence[str], name: str = "PID") -> System:
    """State space of MATLAB's parallel PID ``Kp + Ki/s + Kd s/(Tf s + 1)`` (one loop).

    ``Kd != 0`` needs ``Tf > 0`` (a proper derivative). States: the integrator (if ``Ki``) and
    the derivative filter (if ``Kd``).
    """
    for label, v in (("Kp", Kp), ("Ki", Ki), ("Kd", Kd), ("Tf", Tf)):
        if not np.isfinite(v):
            raise InputFormatError(f"PID {name!r}: {label} must be finite, found {v}")
    if Kd != 0 and not Tf > 0:
        raise InputFormatError(f"PID {name!r}: a derivative term Kd = {Kd} needs a filter time "
                               f"constant Tf > 0, found Tf = {Tf}")
    A, B, C = [], [], []
    D = Kp + (Kd / Tf if Kd else 0.0)
    if Ki:
        A.append(0.0), B.append(1.0), C.append(Ki)
    if Kd:
        A.append(-1.0 / Tf), B.append(1.0), C.append(-Kd / Tf**2)
    n = len(A)
    return System(np.diag(A) if n else np.zeros((0, 0)), np.array(B).reshape(n, 1),
                  np.array(C).reshape(1, n), [[D]], inputs, outputs, None, name)


def read_design(path: str | Path, plant: Plant, *, tool: str | None = None) -> Design:
    """Read one external design file (formats: module docstring)."""
    path = Path(path)
    fields = load_fields(path)
    reported = None
    for key in ("gamma", "reported_gamma", "fopt", "gam"):
        if key in fields:
            try:
                reported = float(np.asarray(fields[key], dtype=float).reshape(-1)[0])
            except (TypeError, ValueError, IndexError) as exc:
                raise InputFormatError(f"{path}: field {key!r} must be a number") from exc
            break
    tool_name = tool or str(fields.get("tool", "external"))
    if isinstance(tool_name, list):
        tool_name = str(tool_name[0])
    if "Kp" in fields:
        def num(k: str) -> float:
            return float(np.asarray(fields.get(k, 0.0), dtype=float).reshape(-1)[0])

        ins = fields.get("inputs", [plant.y[0]] if len(plant.y) == 1 else None)
        outs = fields.get("outputs", [plant.u[0]] if len(plant.u) == 1 else None)
        if ins is None or outs is None:
            raise InputFormatError(f"{path}: PID block values need 'inputs' and 'outputs' "
                                   f"(one measurement, one control) for a plant with "
                                   f"y = {list(plant.y)} and u = {list(plant.u)}")
        ctrl = pid_controller(num("Kp"), num("Ki"), num("Kd"), num("Tf"),
                              inputs=[str(i) for i in np.atleast_1d(ins)],
                              outputs=[str(o) for o in np.atleast_1d(outs)], name=path.stem)
    else:
        ctrl = controller_from_dict(fields, plant, name=path.stem, where=str(path))
    return Design(tool_name, ctrl, reported, str(path))


def _agreement(reported: float | None, lo: float | None, hi: float | None, certified: bool,
               stable: bool | None, rtol: float) -> tuple[str, float | None]:
    if reported is None:
        return "unverified", None
    if stable is False:
        return ("contradicted" if math.isfinite(reported) else "agrees"), None
    if lo is not None and reported < lo * (1 - rtol):
        return "contradicted", reported / lo - 1
    if certified and hi is not None:
        if reported > hi * (1 + rtol):
            return "conservative", reported / hi - 1
        return "agrees", reported / (0.5 * (lo + hi)) - 1 if lo is not None else None
    return "unverified", (reported / lo - 1) if lo else None


def compare(plant: Plant, designs: Sequence[Design], *, any_controller: Any = None,
            gamma_full: float | None = None, report_rtol: float = REPORT_RTOL,
            certify: Callable[..., Any] | None = None, **certify_opts: Any) -> Comparison:
    """Certify each design on ``plant`` and compare with what its tool reported.

    Parameters
    ----------
    plant : Plant
        The common plant (its ``w -> z`` channel is the performance measure).
    designs : sequence of Design
    any_controller : AnyControllerBracket, optional
        The certified bracket ``[L, U]`` of any controller
        (:func:`lmi_codesign.certify.fullorder.place.any_controller_bracket`); each row gets
        ``cost_vs_U = gamma_hi / U - 1`` and ``gap_vs_L = gamma_hi / L - 1`` (None when that
        side is not proven or the design not certified).
    gamma_full : float, optional
        The float full-order optimum, shown as an estimate (never used as a bound).
    report_rtol : float
        Relative rounding allowed on reported values (tools print 4-6 digits; default
        :data:`~lmi_codesign.tolerances.REPORT_RTOL`).
    certify : callable, optional
        Replacement for :func:`lmi_codesign.certify.certify_system` (for testing).
    """
    if not designs:
        raise InputFormatError("compare: expected at least one design, found none")
    if certify is None:
        from .certify import certify_system as certify
    rows = []
    for d in designs:
        cl = plant.closed_loop(d.controller)
        b = certify(cl, **certify_opts)
        agreement, rel = _agreement(d.reported_gamma, b.gamma_lo, b.gamma_hi, b.certified,
                                    b.stable, report_rtol)
        hi = b.gamma_hi if b.certified else None
        cost = any_controller.cost_vs_U(hi) if any_controller is not None else None
        gap = any_controller.gap_vs_L(hi) if any_controller is not None else None
        rows.append(ComparisonRow(d.tool, d.source, d.reported_gamma, b.gamma_lo,
                                  hi, bool(b.certified),
                                  b.stable, agreement, rel, cost, gap, d.controller.n_states,
                                  float(getattr(b, "time_s", float("nan")))))
    notes = []
    if any(r.flagged for r in rows):
        notes.append("! contradicted: the certificate proves the reported gamma wrong "
                     "(below the proven lower bound, or the loop is not stable)")
    if any_controller is not None:
        notes += list(any_controller.notes)
    return Comparison(plant.name, tuple(rows), gamma_full, tuple(notes), any_controller)
