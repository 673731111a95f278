"""The ELMO report folder: Markdown + HTML, figures, certificates, ``summary.json``.

Sections (each a level-2 heading, checked by the tests): ``Configuration``, ``Table 2``,
``Lower bound``, ``Nesting``, ``Payload mass``, ``Simulation``, ``Figures``, ``Certificates``,
``Timing``, ``Notes``.
"""

from __future__ import annotations

import html
import json
import math
import time
from pathlib import Path
from typing import Mapping

import numpy as np

from .simulation import MISALIGNMENT_BUDGET_MM, POINTING_BUDGET_DEG
from .strategies import PAPER_TABLE2

__all__ = ["SECTIONS", "hub_zero_bound", "write_report"]

SECTIONS = ("Configuration", "Table 2", "Lower bound", "Nesting", "Payload mass", "Simulation",
            "Figures", "Certificates", "Timing", "Notes")


def hub_zero_bound(model, options, mass: float) -> tuple[float, float]:
    """Zero-interpolation estimate: ``|W_z(j w0)|`` at the hub channel's first zero ``w0``.

    The hub torque -> hub angle channel has a lightly damped zero ``z0`` (anti-resonance)
    inside the template band. Since ``S = 1/(1 + G K / s^2)`` and ``G(z0) = 0``, ``S(z0) = 1``
    for *every* controller without a pole at ``z0``; ``z0`` is within ``Re z0 / |z0|`` (modal
    damping, 0.5 %) of the axis, so ``|W_z S|`` near ``j |z0|`` is approximately
    ``|W_z(j |z0|)|``. This is an estimate (not a proof: ``z0`` is not on the axis); the
    full-order gamma is the rigorous lower bound. Returns ``(f0 [Hz], |W_z(j w0)|)``.
    """
    from ..systems import System

    sys = model.closed_system(mass)
    i, j = sys.output_index(["theta_ddot"])[0], sys.input_index(["T_hub"])[0]
    A, b, c, d = sys.A, sys.B[:, [j]], sys.C[[i]], sys.D[[i]][:, [j]]
    # zeros of the SISO channel: eigenvalues of A - b d^{-1} c
    z = np.linalg.eigvals(A - b @ c / d[0, 0])
    z = z[(np.abs(z) > 1e-6) & (z.imag > 0)]
    w0 = float(np.min(np.abs(z)))
    w, xi = options.omega, options.xi
    s = 1j * w0
    val = abs((s * s + 2 * xi * w * s + w * w) / (s * s))
    _ = System
    return w0 / (2 * np.pi), float(val)


def _fmt(x, nd=4):
    if x is None:
        return "-"
    if isinstance(x, float) and (math.isinf(x) or math.isnan(x)):
        return str(x)
    return f"{x:.{nd}f}" if isinstance(x, float) else str(x)


def write_report(out: Path, *, model, designs: Mapping, sims: Mapping, fronts: Mapping,
                 options, codesign, timings: Mapping, gamma_full: Mapping | None = None,
                 robust: Mapping | None = None, run_info: Mapping | None = None) -> dict:
    """Write the report folder and return the summary dictionary (also ``summary.json``)."""
    from .plots import plot_pareto, plot_template, plot_time

    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "certificates").mkdir(parents=True, exist_ok=True)
    gamma_full = dict(gamma_full or {})
    robust = dict(robust or {})
    figs: dict[str, list[str]] = {}
    for s, d in designs.items():
        figs[f"template_{s}"] = plot_template(d, out / "figures" / f"template_{s}")
    if sims:
        figs["time"] = plot_time(sims, out / "figures" / "time_pointing",
                                 out / "figures" / "time_commands")
    if fronts:
        figs["pareto"] = plot_pareto(fronts, out / "figures" / "pareto", codesign.target)
    certs = {}
    for s, d in designs.items():
        files = {}
        for ch in d.channels:
            cert = getattr(ch, "certificate", None)
            if cert is not None and ch.certified:
                p = out / "certificates" / f"strategy_{s}_{ch.name}.json"
                cert.write(p)
                files[ch.name] = str(p.relative_to(out))
        if files:
            # the binding channel (largest certified upper bound) carries gamma_perf's bound
            top = max((c for c in d.channels if c.name in files), key=lambda c: c.gamma_hi)
            certs[s] = files[top.name]
            certs[f"{s}:all"] = files
    robust_rows = {s: _robust_row(rc, out, s) for s, rc in robust.items() if rc is not None}
    f0, lb = hub_zero_bound(model, options, options.payload_mass)
    summary: dict = {"variant": model.config.variant, "segments": model.segments,
                     "xi": options.xi, "bandwidth_hz": options.bandwidth_hz,
                     "target": codesign.target, "hub_zero_hz": f0,
                     "zero_interpolation_estimate": lb, "strategies": {},
                     "paper_table2": {k: {"gamma_perf": v[0], "max_Mt": v[1]}
                                      for k, v in PAPER_TABLE2.items()},
                     "run": dict(run_info or {})}
    for s, d in designs.items():
        sim = sims.get(s)
        peaks = {} if sim is None else sim.to_dict()
        fr = fronts.get(s)
        summary["strategies"][s] = {
            "gamma": d.gamma, "gamma_lo": d.gamma_lo, "gamma_hi": d.gamma_hi,
            "certified": d.certified, "payload_mass": d.payload_mass,
            "max_payload_mass_at_target": None if fr is None else fr.max_mass_at_target,
            "misalignment_mm": None if sim is None else sim.max_misalignment_mm,
            "static_misalignment_mm": None if sim is None else sim.static_misalignment_mm,
            "pointing_deg": None if sim is None else sim.max_pointing_deg,
            "max_hub_torque_Nm": peaks.get("max_hub_torque_Nm"),
            "max_voltage_V": peaks.get("max_voltage_V"),
            "specs_met": None if sim is None else bool(
                sim.misalignment_ok and sim.pointing_ok and d.certified
                and d.gamma_hi is not None and d.gamma_hi <= codesign.target),
            "certificate": certs.get(s), "certificates": certs.get(f"{s}:all"),
            "gamma_full": (gamma_full.get(s) or {}).get("gamma_full"),
            "full_order": gamma_full.get(s),
            "robust": robust_rows.get(s), "pareto": None if fr is None else fr.to_dict(),
            "design": d.to_dict(), "timing": dict(timings.get(s, {})),
        }
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=_json_default))
    md = _markdown(summary, designs, figs)
    (out / "report.md").write_text(md)
    (out / "report.html").write_text(_html(md))
    return summary


def _robust_cell(rb: dict | None) -> str:
    if not rb:
        return "-"
    hi = _fmt(rb["gamma_hi"]) if rb["certified"] else "not certified"
    return f"[{_fmt(rb['gamma_lo'])}, {hi}] for [{rb['mass_lo']:.2f}, {rb['mass_hi']:.2f}]"


def _robust_row(rc, out: Path, strategy: str) -> dict:
    """Summary of a robust mass-interval certificate; writes its file when certified."""
    lo, hi = rc.value_range
    row = {"mass_lo": lo, "mass_hi": hi, "gamma_lo": rc.gamma_lo, "gamma_hi": rc.gamma_hi,
           "certified": rc.certified,
           "pieces": sum(len(c.pieces) for c in rc.channels),
           "time_s": sum(c.time_s for c in rc.channels),
           "status": "certified" if rc.certified else "; ".join(
               f"{c.name}: {c.reason}" for c in rc.channels if not c.certified),
           "channels": {c.name: {"gamma_lo": c.gamma_lo, "gamma_hi": c.gamma_hi,
                                 "pieces": len(c.pieces), "certified": c.certified}
                        for c in rc.channels},
           "certificate": None}
    if rc.certified:
        p = out / "certificates" / f"strategy_{strategy}_robust_mass.json"
        rc.write(p)
        row["certificate"] = str(p.relative_to(out))
    return row


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def _markdown(summary: dict, designs: Mapping, figs: Mapping) -> str:
    S = summary["strategies"]
    L = [f"# ELMO co-design report ({summary['variant']} model)", "",
         f"Generated {time.strftime('%Y-%m-%d %H:%M:%S')} by `lmi-codesign elmo`.", "",
         "## Configuration", "",
         f"- model: ELMO, {summary['segments']} segments, variant `{summary['variant']}`",
         f"- SOTAS template: bandwidth {summary['bandwidth_hz']} Hz, damping xi = "
         f"{summary['xi']} (the paper gives no xi), on the hub acceleration sensitivity and "
         "transported to the tip; W_Delta mass maximization over [60, 70] kg; roll-off on "
         "the hub torque.",
         f"- run: {json.dumps(summary['run'])}", "",
         "## Table 2", "",
         "Ours: gamma_perf as a certified interval [gamma_lo, gamma_hi] (proven on the full "
         "model, float64 data taken as exact), the co-designed mass (single formulation), the "
         "certified interval of sup gamma_perf over a mass interval (robust certificate, see "
         "Payload mass), and the largest grid mass whose certified gamma_perf <= "
         f"{summary['target']}.", "",
         "| Strategy | paper gamma_perf | paper max Mt | our gamma_perf (certified) | our Mt "
         "(co-design) | robust: every Mt in [lo, hi] kg | max Mt at target | gamma_full | "
         "specs met |",
         "|---|---|---|---|---|---|---|---|---|"]
    for s, r in S.items():
        p = summary["paper_table2"][s]
        L.append(f"| {s} | {p['gamma_perf']} | {p['max_Mt']} kg | "
                 f"[{_fmt(r['gamma_lo'])}, {_fmt(r['gamma_hi'])}] | "
                 f"{_fmt(r['payload_mass'], 2)} kg | {_robust_cell(r.get('robust'))} | "
                 f"{_fmt(r['max_payload_mass_at_target'], 2)}"
                 f" | {_fmt(r['gamma_full'])} | {r['specs_met']} |")
    L += ["", "## Lower bound", "",
          f"The hub channel (torque -> angle) has a lightly damped zero at "
          f"{summary['hub_zero_hz']:.4f} Hz, inside the 0.173 Hz band. The acceleration "
          "sensitivity equals 1 at that zero for every controller (zero interpolation), so "
          f"gamma_perf >= |W_z(j w0)| = {summary['zero_interpolation_estimate']:.3f} "
          "approximately (the zero is 0.5 % off the axis: an estimate, not a proof). This is "
          "why the paper's gamma_perf = 1.3797 for strategy I cannot be reached with the "
          "paper's data under this reading of S_q; the paper's model or S_q must differ in "
          "ways its text does not state. We do not tune the formulation to match it.", "",
          "Full-order bound (`lmi_codesign.elmo.gap`): gamma_full is a lower bound of "
          "gamma_perf for *every* controller of the strategy's signals (any order, any "
          "structure), the largest defensible lower bound of the full-order H-infinity optimum "
          "over the hub and tip channels. On these channels the disturbance does not reach the "
          "measurements (D21 = 0) and D11 = 1, so the feedthrough (Parrott) bound gives "
          "gamma_full >= 1; the elimination-LMI values (about 1.01-1.06) are not used, because "
          "the problems are singular and the solver's optimum depends on the realization "
          "(`summary.json` -> full_order). The gap gamma_hi / gamma_full - 1 is therefore an "
          "upper bound of the distance to the best possible controller, not an estimate of it.",
          ""]
    for s, r in S.items():
        fo = r.get("full_order")
        if fo:
            L.append(f"- {s}: gamma_full = {_fmt(fo['gamma_full'])}, gap gamma_hi/gamma_full - 1"
                     f" = {_fmt(fo['gap'])} (trustworthy: {fo['trustworthy']}; {fo['reason']})")
        else:
            L.append(f"- {s}: full-order bound not computed in this run")
    L += ["",
          "## Nesting", "",
          "II contains I (PD(y) = 0), III contains I (piezo gains = 0) and IV contains II and "
          "III (PD(y) = PI(y) = 0, or piezo gains = 0): each strategy is seeded with the "
          "designs nested in it (I -> II, III; II, III -> IV), and an embedded design is kept "
          "when the richer search does not improve the certified bound.", ""]
    for a, b in (("I", "II"), ("III", "IV")):
        if a in S and b in S and S[a]["gamma_hi"] is not None and S[b]["gamma_hi"] is not None:
            ok = S[b]["gamma_hi"] <= S[a]["gamma_hi"]
            L.append(f"- gamma_hi({b}) = {S[b]['gamma_hi']:.6g} <= gamma_hi({a}) = "
                     f"{S[a]['gamma_hi']:.6g}: {ok}"
                     + (" (embedded design kept)" if designs[b].fallback else ""))
    L += ["", "## Payload mass", "",
          "Single formulation: the mass delta is tuned in the augmented controller against "
          "W_Delta (1 - delta). Trade-off: the controller re-tuned at fixed masses, each "
          "certified.", "",
          "Robustness over a mass interval: the design's controller (tuned at its co-designed "
          "mass) is certified for *every* mass of the interval by a verified covering: on each "
          "piece the payload-mass LFR is re-centred, D-scaled and a robust bounded-real "
          "inequality proven in ball arithmetic (`lmi_codesign.certify.robust`, theorem in "
          "`lmi_codesign.certify.robust_exact`); the lower end is the proven norm at the worst "
          "sampled mass. Each Pareto point is proven at its own mass.", ""]
    for s, r in S.items():
        fr = r["pareto"]
        if fr:
            pts = ", ".join(f"{p['mass']:.2f} kg: [{_fmt(p['gamma_lo'])}, {_fmt(p['gamma_hi'])}]"
                            for p in fr["points"])
            L.append(f"- {s}: Pareto (re-tuned per mass) {pts}")
        rb = r.get("robust")
        if rb:
            L.append(f"  - robust, every Mt in [{rb['mass_lo']:.2f}, {rb['mass_hi']:.2f}] kg: "
                     f"sup gamma_perf in [{_fmt(rb['gamma_lo'])}, {_fmt(rb['gamma_hi'])}] "
                     f"({rb['pieces']} pieces, {rb['time_s']:.0f} s; {rb['status']})"
                     + (f", certificate `{rb['certificate']}`" if rb.get("certificate") else ""))
        else:
            L.append("  - robust mass-interval certificate not computed in this run")
    L += ["", "## Simulation", "",
          "Thermal torque at the mast tip entering eclipse (profile in "
          "`lmi_codesign.elmo.simulation`): budgets 17 mm misalignment, 0.08 deg pointing. "
          "The paper gives no piezo voltage limit and the formulation puts no weight on the "
          "voltages (the piezo loops have no roll-off channel), so the peak voltage is "
          "reported, not checked: compare it with the patches' rating (typically a few hundred "
          "volts for PZT). III's PD on the patch charge holds a static voltage proportional to "
          "the static strain, and IV's PI(y) cancels the static tip deflection, which at "
          "0.2-0.6 um/V per patch takes kilovolts per millimetre.", "",
          "| Strategy | max misalignment [mm] | static [mm] | <= 17 mm | max pointing [deg] | "
          "<= 0.08 deg | max hub torque [N m] | max piezo voltage [V] |",
          "|---|---|---|---|---|---|---|---|"]
    for s, r in S.items():
        if r["misalignment_mm"] is None:
            continue
        L.append(f"| {s} | {r['misalignment_mm']:.3f} | {r['static_misalignment_mm']:.3f} | "
                 f"{r['misalignment_mm'] <= MISALIGNMENT_BUDGET_MM} | {r['pointing_deg']:.5f} "
                 f"| {r['pointing_deg'] <= POINTING_BUDGET_DEG} | {r['max_hub_torque_Nm']:.3f} "
                 f"| {r['max_voltage_V']:.0f} |")
    L += ["", "## Figures", ""]
    for k, names in figs.items():
        png = [n for n in names if n.endswith(".png")]
        for n in png:
            L.append(f"![{k}](figures/{n})")
    L += ["", "## Certificates", "",
          "One JSON certificate per channel closed loop of each design (full model); the "
          "listed file is the binding channel's, whose upper bound is gamma_perf's. Check with "
          "`lmi-codesign verify FILE`.", ""]
    for s, r in S.items():
        L.append(f"- {s}: `{r['certificate']}`")
    L += ["", "## Timing", "", "| Strategy | synthesis [s] | certification [s] | simulation [s]"
          " | Pareto [s] | robust [s] | states |", "|---|---|---|---|---|---|---|"]
    for s, r in S.items():
        t = r["timing"]
        L.append(f"| {s} | {_fmt(t.get('synthesis'), 1)} | {_fmt(t.get('certification'), 1)} | "
                 f"{_fmt(t.get('simulation'), 2)} | {_fmt(t.get('pareto'), 1)} | "
                 f"{_fmt(t.get('robust'), 1)} | {t.get('states', '-')} |")
    L += ["", "## Notes", "",
          "- The search runs on a modal truncation; every candidate is re-evaluated and the "
          "result certified on the full model.",
          "- Floating-point norms are cross-checked at every closed-loop pole frequency "
          "(`checked_gamma`); only the certified interval is a proof.", ""]
    return "\n".join(L)


def _html(md: str) -> str:
    body = []
    for line in md.splitlines():
        if line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("!["):
            src = line[line.index("(") + 1:-1]
            body.append(f'<img src="{html.escape(src)}" style="max-width:100%">')
        elif line.startswith("|"):
            if set(line) <= set("|-"):
                continue
            cells = [html.escape(c.strip()) for c in line.strip("|").split("|")]
            body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    out, in_table = [], False
    for b in body:
        if b.startswith("<tr>") and not in_table:
            out.append("<table border=1>")
            in_table = True
        if not b.startswith("<tr>") and in_table:
            out.append("</table>")
            in_table = False
        out.append(b)
    if in_table:
        out.append("</table>")
    return "<html><head><meta charset='utf-8'><title>ELMO report</title></head><body>" + \
        "\n".join(out) + "</body></html>"
