"""Summary of an ELMO model: frequencies, rigid mass at G, states, piezo data, paper figures.

Every figure is computed from the model (or, where said, from the monolithic FE model of the
same data); the paper's figures (0.62 Hz, 9800 kg m^2) are listed beside ours with the reason
for each difference (:doc:`/elmo`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .damping import modal_frequencies_and_damping
from .elmo import ElmoModel
from .elmo_build import assemble, elmo_fe_model
from .elmo_config import (ATTACHMENT, EPS33_PAPER, PAPER, SEGMENT_LENGTH, SEGMENT_MASS,
                          mast_section)

__all__ = ["ElmoSummary", "summarize"]


def _zeros(sys, inp: str, out: str) -> tuple[np.ndarray, np.ndarray]:
    """Oscillatory transmission zeros of a SISO channel with nonzero D: ([Hz], damping)."""
    s = sys.subsystem([inp], [out])
    d = float(s.D[0, 0])
    return modal_frequencies_and_damping(s.A - s.B @ s.C / d)


def _modes(freq: np.ndarray, damp: np.ndarray, count: int) -> list[dict]:
    return [{"frequency_hz": float(f), "damping": float(z)}
            for f, z in zip(freq[:count], damp[:count])]


@dataclass(frozen=True)
class ElmoSummary:
    """Figures of an ELMO model (SI units; frequencies in Hz). ``to_dict`` is JSON-ready."""

    variant: str
    segments: int
    payload_mass: float
    mass_range: tuple[float, float]
    n_states: int
    n_rigid_states: int
    states_per_segment: int
    modes_per_segment: str
    damping: float
    damping_model: str
    nominal_mass: float
    mast_length: float
    EI: float
    EI_tabulated: float
    ei_factor: float
    EA: float
    flexible_frequencies_hz: list[float]
    first_frequency_range_hz: tuple[float, float]
    clamped_hub_first_frequency_hz: float
    hub_antiresonances_hz: list[float]
    modes: list[dict]
    hub_zeros: list[dict]
    first_mode_hz: float
    first_mode_damping: float
    rigid_mass_matrix_G: list[list[float]]
    total_mass: float
    inertia_G: float
    tip_compliance_clamped: float
    tip_budget_m: float
    patch: dict
    paper: dict
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)

    def format(self) -> str:
        """Human-readable summary (what ``lmi-codesign model elmo`` prints)."""
        f = self.flexible_frequencies_hz
        p = self.patch
        M = np.asarray(self.rigid_mass_matrix_G)
        pf, pI = self.paper["first_flexible_mode_hz"], self.paper["inertia_G_kgm2"]
        lines = [
            f"ELMO model ({self.variant}), N = {self.segments} segments, payload "
            f"{self.payload_mass:g} kg (LFR range {self.mass_range[0]:g}-{self.mass_range[1]:g}"
            f" kg)",
            f"  mast: length {self.mast_length:.2f} m, EI = {self.EI:.4g} N m^2 "
            f"(x{self.ei_factor:.4f} of tabulated {self.EI_tabulated:.4g}), EA = {self.EA:.4g} N",
            f"  states: {self.n_states} ({self.n_rigid_states} rigid: hub angle/rate double "
            f"integrator; {self.states_per_segment} per segment: {self.modes_per_segment}), "
            f"modal damping {self.damping:g} on the "
            + ("assembled modes" if self.damping_model == "assembled" else
               "clamped segment modes"),
            "  assembled free-floating modes at "
            f"{self.payload_mass:g} kg [Hz (damping %)]: "
            + ", ".join(f"{m['frequency_hz']:.4f} ({100 * m['damping']:.3g} %)"
                        for m in self.modes[:6]) + (" ..." if len(self.modes) > 6 else ""),
            f"  first mode over the payload range {self.mass_range[0]:g}-{self.mass_range[1]:g}"
            f" kg: {self.first_frequency_range_hz[0]:.4f} - {self.first_frequency_range_hz[1]:.4f}"
            f" Hz; hub clamped: {self.clamped_hub_first_frequency_hz:.4f} Hz",
            "  hub channel T_hub -> theta_ddot zeros (anti-resonances) [Hz (damping %)]: "
            + ", ".join(f"{z['frequency_hz']:.4f} ({100 * z['damping']:.3g} %)"
                        for z in self.hub_zeros[:3]),
            f"  rigid mass matrix at G [x, y, theta] (total mass {self.total_mass:.2f} kg):",
        ]
        lines += ["    [" + ", ".join(f"{v:10.2f}" for v in row) + "]" for row in M]
        lines += [
            f"  tip compliance relative to the hub (hub clamped): "
            f"{self.tip_compliance_clamped:.5g} m/N",
            f"  piezo (per segment): g_a = {p['actuation_gain']:.4g} N m/V, C_T = "
            f"{p['free_capacitance'] * 1e9:.3f} nF, C_S = {p['blocked_capacitance'] * 1e9:.3f} "
            f"nF, k31^2 = {p['k31_squared']:.4f}; Q/v(0) = "
            + ", ".join(f"{v * 1e9:.3f}" for v in p["charge_per_volt_dc"]) + " nF",
            "  piezo static tip authority [um/V]: "
            + ", ".join(f"{v * 1e6:.3f}" for v in p["tip_authority"])
            + f" (tip budget {self.tip_budget_m * 1e3:.1f} mm)",
            "  paper vs ours:",
            f"    first flexible mode: paper {pf:g} Hz, ours {f[0]:.4f} Hz "
            f"({100 * (f[0] / pf - 1):+.1f} %)",
            f"    inertia at G: paper {pI:g} kg m^2, ours {self.inertia_G:.1f} kg m^2 "
            f"({100 * (self.inertia_G / pI - 1):+.1f} %)",
            "  data choices and differences:",
        ]
        lines += [f"    - {n}" for n in self.notes]
        return "\n".join(lines)


def summarize(model: ElmoModel) -> ElmoSummary:
    """Compute the :class:`ElmoSummary` of a model."""
    cfg = model.config
    N, m = cfg.segments, cfg.payload_mass
    lo, hi = cfg.mass_range
    acc = model.acceleration_system(m)
    freqs = model.flexible_frequencies(m)
    f_lo, f_hi = model.flexible_frequencies(lo)[0], model.flexible_frequencies(hi)[0]
    fe_clamped, _ = elmo_fe_model(cfg, model.ei_factor, m, clamped=True)
    f_cl = float(fe_clamped.frequencies(count=1)[0][0])
    mf, mz = modal_frequencies_and_damping(acc.A)
    zf, zz = (_zeros(acc, "T_hub", "theta_ddot") if cfg.hub == "free"
              else (np.zeros(0), np.zeros(0)))
    M = model.rigid_mass_matrix(m)
    compliance, authority, q_dc = _clamped_dc_gains(model)
    patch = cfg.patch(0)
    sec = mast_section(model.ei_factor)
    budget = cfg.mast_length * np.tan(np.radians(PAPER["misalignment_deg"]))
    md = cfg.modes
    modes_txt = ("all FE modes" if md is None else
                 f"{md} clamped modes" + (" + static augmentation" if cfg.static_augmentation
                                          else " (no static augmentation)"))
    seg_states = [s for s in model.system.states if s.startswith("seg1.")]
    notes = _notes(model, freqs, M, mz)
    return ElmoSummary(
        variant=cfg.variant, segments=N, payload_mass=m, mass_range=(lo, hi),
        n_states=model.system.n_states, n_rigid_states=len(model.rigid_states),
        states_per_segment=len(seg_states), modes_per_segment=modes_txt, damping=cfg.damping,
        damping_model=cfg.damping_model, nominal_mass=cfg.nominal_mass,
        mast_length=cfg.mast_length, EI=sec.EI, EI_tabulated=mast_section().EI,
        ei_factor=model.ei_factor, EA=sec.EA, flexible_frequencies_hz=[float(v) for v in freqs],
        first_frequency_range_hz=(float(f_lo), float(f_hi)),
        clamped_hub_first_frequency_hz=f_cl,
        hub_antiresonances_hz=[float(v) for v in zf],
        modes=_modes(mf, mz, 12), hub_zeros=_modes(zf, zz, 6),
        first_mode_hz=float(mf[0]), first_mode_damping=float(mz[0]),
        rigid_mass_matrix_G=M.tolist(), total_mass=float(M[0, 0]), inertia_G=float(M[2, 2]),
        tip_compliance_clamped=compliance, tip_budget_m=float(budget),
        patch={"actuation_gain": patch.actuation_gain,
               "free_capacitance": patch.free_capacitance,
               "blocked_capacitance": patch.blocked_capacitance,
               "k31_squared": patch.k31_squared, "mass": patch.mass,
               "positions": list(cfg.patch_position), "offset": cfg.patch_offset,
               "eps33": cfg.eps33, "charge_per_volt_dc": q_dc, "tip_authority": authority,
               "stiffness_modelled": cfg.patch_stiffness, "mass_modelled": cfg.patch_mass},
        paper=dict(PAPER), notes=notes)


def _clamped_dc_gains(model: ElmoModel) -> tuple[float, list[float], list[float]]:
    """Static gains of the clamped-hub flexible model (attitude states removed): the tip
    compliance, each patch's tip authority and each patch's charge per volt."""
    cfg = model.config
    N, m = cfg.segments, cfg.payload_mass
    clamped = assemble(cfg, model.ei_factor, lfr=False, payload_mass=m, hub="clamped")
    keep = [i for i, s in enumerate(clamped.states) if not s.startswith("att.")]
    flex = clamped.subsystem(["Fy_tip"] + list(model.voltages),
                             ["y_tip"] + list(model.charges) +
                             [f"Q{k + 1}" for k in range(N)])
    flex = type(flex)(flex.A[np.ix_(keep, keep)], flex.B[keep], flex.C[:, keep], flex.D,
                      flex.inputs, flex.outputs, [flex.states[i] for i in keep])
    dc = flex.dcgain()
    compliance = float(dc[0, 0])
    authority = [float(dc[0, 1 + k]) for k in range(N)]
    q_dc = [float(dc[1 + N + k, 1 + k]) for k in range(N)]
    return compliance, authority, q_dc


def _notes(model: ElmoModel, freqs: np.ndarray, M: np.ndarray, mz: np.ndarray) -> list[str]:
    """The modelling notes of the summary (where and why the model departs from the paper)."""
    cfg = model.config
    N, m = cfg.segments, cfg.payload_mass
    lo, hi = cfg.mass_range
    patch = cfg.patch(0)
    bare = replace(cfg, patch_stiffness=False, patch_mass=False)
    fe_bare, _ = elmo_fe_model(bare, model.ei_factor, m)
    f_bare = float(fe_bare.frequencies(count=4)[0][0])
    lever2 = cfg.mast_length**2 + ATTACHMENT[1] ** 2     # squared distance G -> tip
    return [
        f"segments: N = {N} (not stated in the paper; N = 3 fits its inertia and 17 mm budget)",
        "mast section: tube D = 141 mm, t = 9.53 mm, E = 1.13 GPa -> I = 8.549e-6 m^4 "
        f"(EI {mast_section().EI:.4g} N m^2), rho A = {SEGMENT_MASS / SEGMENT_LENGTH:.4f} kg/m",
        ("EI as tabulated: the first free-floating mode is "
         f"{freqs[0]:.4f} Hz, not the paper's 0.62 Hz (the paper's EI must differ)"
         if cfg.variant == "tabulated" else
         f"EI calibrated: factor {model.ei_factor:.5f} solved (Brent, monolithic FE, hub free, "
         f"{cfg.calibration_mass:g} kg payload) so that the first free-floating mode is "
         f"{cfg.target_frequency_hz:g} Hz"),
        f"inertia at G: ours {M[2, 2]:.1f} kg m^2 at {m:g} kg vs the paper's 9800 "
        f"({100 * (M[2, 2] / PAPER['inertia_G_kgm2'] - 1):+.1f} %); with our data 9800 would "
        f"need a payload of {m + (PAPER['inertia_G_kgm2'] - M[2, 2]) / lever2:.1f} kg (point "
        f"mass at the tip of the {cfg.mast_length:.2f} m mast); the paper states neither N nor "
        "the payload mass of its 9800",
        f"eps33^T = {cfg.eps33:.3g} F/m used; the paper prints {EPS33_PAPER:g} F/m, below the "
        "vacuum permittivity, which gives k31^2 = 708 and a negative blocked capacitance",
        f"patch: {patch.length * 1e3:g} x {patch.width * 1e3:g} x {patch.thickness * 1e3:g} mm at "
        f"x = {', '.join(f'{x:g}' for x in cfg.patch_position)} m of each segment, z_p = "
        f"{cfg.patch_offset * 1e3:g} mm (outer surface + t_p/2; neutral-axis shift ignored)",
        ("patch stiffness and mass modelled" if cfg.patch_stiffness and cfg.patch_mass else
         f"patch stiffness {'on' if cfg.patch_stiffness else 'off'}, patch mass "
         f"{'on' if cfg.patch_mass else 'off'}")
        + f" (bare-mast first mode: {f_bare:.4f} Hz)",
        "misalignment spec: 0.08 deg = 17 mm at the tip of the 12.18 m mast (the paper's "
        "'5 arcsec' is inconsistent with 0.08 deg = 288 arcsec)",
        (f"damping (not in the paper): ratio {cfg.damping:g} on every assembled free-floating "
         f"mode at the nominal {cfg.nominal_mass:g} kg (classical modal damping; at "
         f"{hi:g} kg the first mode has {100 * _first_damping(model, hi):.3g} %)"
         if cfg.damping_model == "assembled" else
         f"damping (not in the paper): ratio {cfg.damping:g} on every clamped segment mode; "
         f"the assembled modes are lighter (first mode {100 * mz[0]:.3g} %)"),
        "payload: point mass at the mast tip; LFR parameter payload_mass, delta = 0 at the "
        f"nominal {model.parameter.nominal:g} kg (the paper's expected mass), scale "
        f"{model.parameter.scale:g} kg (delta = 1 at {model.parameter.high:g} kg), delta "
        "repeated twice (x and y); design range "
        f"[{lo:g}, {hi:g}] kg = delta in [{model.parameter.to_delta(lo):g}, "
        f"{model.parameter.to_delta(hi):g}]",
        "hub: free-floating; theta and theta_dot integrate the hub angular acceleration (rigid-"
        "body double integrator, two poles at 0)" if cfg.hub == "free" else
        "hub: clamped (cantilevered mast)",
    ]


def _first_damping(model: ElmoModel, mass: float) -> float:
    return float(modal_frequencies_and_damping(model.acceleration_system(mass).A)[1][0])
