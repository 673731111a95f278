"""Figures of the ELMO co-design (matplotlib, Agg backend; PNG and PDF).

* :func:`plot_template` -- singular values of the template-weighted channels' *unweighted*
  acceleration sensitivity with the template ``1/|W_z|`` as in the paper's Fig. 5 (the
  admissible region lies below the template curve, shaded);
* :func:`plot_time` -- the tip-torque scenario: misalignment and pointing (Fig. 6), hub torque
  and piezo voltages (Fig. 7);
* :func:`plot_pareto` -- certified gamma_perf vs payload mass per strategy.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

__all__ = ["plot_template", "plot_time", "plot_pareto"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> list[str]:
    out = []
    for ext in ("png", "pdf"):
        p = path.with_suffix(f".{ext}")
        fig.savefig(p, dpi=120, bbox_inches="tight")
        out.append(p.name)
    return out


def plot_template(design, path: Path) -> list[str]:
    """Weighted channel singular values and the unit level (gamma = 1), per channel."""
    plt = _plt()
    problem = design.config.problem()
    w = np.logspace(-2, 2.5, 600)
    fig, ax = plt.subplots(figsize=(7, 4))
    opts = design.config.options
    wz = np.abs(((1j * w) ** 2 + 2 * opts.xi * opts.omega * 1j * w + opts.omega ** 2)
                / (1j * w) ** 2)
    for ch, cl in zip(problem.channels, problem.closed_loops(design.theta)):
        if cl.n_states == 0 or ch.name not in ("hub", "tip"):
            continue
        s = np.linalg.svd(cl.freqresp(w), compute_uv=False)[:, 0]
        ax.loglog(w / (2 * np.pi), s / wz, label=f"|S| ({ch.name})")
    ax.fill_between(w / (2 * np.pi), 1e-4, 1 / wz, color="gold", alpha=0.3,
                    label="template 1/|W_z|")
    ax.loglog(w / (2 * np.pi), design.gamma / wz, "k--", lw=0.8,
              label=f"gamma_perf/|W_z| ({design.gamma:.3g})")
    ax.axvline(opts.bandwidth_hz, color="grey", lw=0.6)
    ax.set_ylim(1e-3, 1e2)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("acceleration sensitivity")
    ax.set_title(f"Strategy {design.strategy}: acceleration sensitivity and SOTAS template")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", lw=0.3)
    names = _save(fig, path)
    plt.close(fig)
    return names


def plot_time(sims: Mapping[str, object], path_pointing: Path, path_commands: Path
              ) -> list[str]:
    """Figs. 6 and 7 of the paper for all strategies."""
    from .simulation import MISALIGNMENT_BUDGET_MM, POINTING_BUDGET_DEG

    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for s, r in sims.items():
        a1.plot(r.t, r.misalignment_mm, label=s)
        a2.plot(r.t, r.pointing_deg, label=s)
    for a, b in ((a1, MISALIGNMENT_BUDGET_MM), (a2, POINTING_BUDGET_DEG)):
        a.axhline(b, color="r", ls="--", lw=0.8)
        a.axhline(-b, color="r", ls="--", lw=0.8)
        a.grid(True, lw=0.3)
        a.legend(fontsize=7)
    a1.set_ylabel("payload misalignment [mm]")
    a2.set_ylabel("hub pointing error [deg]")
    a2.set_xlabel("time [s]")
    names = _save(fig, path_pointing)
    plt.close(fig)
    fig, axes = plt.subplots(1 + len(sims), 1, figsize=(7, 2 + 1.6 * len(sims)), sharex=True)
    for s, r in sims.items():
        axes[0].plot(r.t, r.hub_torque, label=s)
    axes[0].set_ylabel("hub torque [N m]")
    axes[0].legend(fontsize=7)
    for a, (s, r) in zip(axes[1:], sims.items()):
        for i in range(r.voltages.shape[1]):
            a.plot(r.t, r.voltages[:, i], label=f"v{i + 1}")
        a.set_ylabel(f"{s}: piezo [V]")
        if r.voltages.shape[1]:
            a.legend(fontsize=7)
        a.grid(True, lw=0.3)
    axes[-1].set_xlabel("time [s]")
    names += _save(fig, path_commands)
    plt.close(fig)
    return names


def plot_pareto(fronts: Mapping[str, object], path: Path, target: float) -> list[str]:
    """Certified gamma_perf (upper bound) vs payload mass per strategy."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for s, f in fronts.items():
        m = [p.mass for p in f.points]
        g = [p.gamma_hi if p.gamma_hi is not None else np.nan for p in f.points]
        ax.plot(m, g, "o-", label=s)
    ax.axhline(target, color="r", ls="--", lw=0.8, label=f"target {target}")
    ax.set_xlabel("payload mass Mt [kg]")
    ax.set_ylabel("certified gamma_perf (upper bound)")
    ax.set_yscale("log")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    names = _save(fig, path)
    plt.close(fig)
    return names
