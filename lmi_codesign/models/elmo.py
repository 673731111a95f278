"""The ELMO spacecraft (Extra Long Mast Observatory) as a TITOP assembly in LFR form.

Reference: J. A. Perez, C. Pittet, D. Alazard, T. Loquen, "Integrated control/structure design
of a large space structure using structured H-infinity control", IFAC-PapersOnLine 49(17),
2016, doi:10.1016/j.ifacol.2016.09.052 (its Table 1 gives the data below). Data flags and check
values: the documentation's :doc:`/elmo` and :doc:`/titop` pages.

Model: a rigid hub (500 kg, 250 kg m^2, centre of mass G) carries at ``P = (0, 1)`` m a straight
mast of ``N`` identical segments (4.060 m, 2.737 kg, tube 141 mm x 9.53 mm, E = 1.13 GPa)
along the hub x axis (perpendicular to GP), each an actuated TITOP model with one piezo patch,
and a point payload ``M_t`` at the tip whose mass is an LFR parameter over [60, 70] kg.

Data choices (each is also listed by :meth:`ElmoModel.summary`):

* **N = 3** segments by default: not stated by the paper; N = 3 gives I_G = 9625 kg m^2 at
  60 kg (paper: 9800, -1.8 %) and 0.08 deg over the 12.18 m mast is 17.0 mm, the paper's tip
  budget (:doc:`/elmo`).
* **Mast section**: thin-wall tube of the table, ``I = pi (D^4 - d^4) / 64 = 8.549e-6 m^4``,
  ``EI = 9.66e3 N m^2``, ``EA = 4.45e6 N``, ``rho A = 2.737 / 4.060 kg/m``.
* **Variants**: ``"tabulated"`` uses that EI; ``"calibrated"`` scales the mast EI by the factor
  that puts the first free-floating flexible mode at 0.62 Hz (the paper's figure). The factor is
  *solved for* (Brent's method on the monolithic FE model, hub free, payload at
  ``calibration_mass`` = 60 kg), not hard-coded; it is about 2.0 for N = 3 (:doc:`/elmo`).
* **eps33^T = 1.59e-8 F/m**, not the paper's 1.59e-12 F/m (non-physical, :doc:`/elmo`).
* **Patch offset z_p = 71.5 mm** (outer tube surface + t_p/2, neutral-axis shift ignored),
  so ``g_a = -1.61e-2 N m/V``; configurable (:doc:`/elmo`).
* **Patch structure**: the patch's own stiffness ``E_p b_p t_p z_p^2`` (1.5e4 N m^2, more than
  the mast's EI, over 80 mm) and mass (36.5 g) are modelled by default, as the electromechanical
  law behind ``C_S`` requires; this reproduces the reference piezo checks (``Q/v(0) = 1.856e-8
  F``, 0.63/0.42/0.21 um/V). The bare-mast check values (f1 = 0.4351 Hz, the rigid mass matrix,
  6.2350e-2 m/N) are those of ``patch_stiffness=False, patch_mass=False``.
* **Patch position**: at the root of each segment (x = 0 to 80 mm), configurable.
* **Damping** (not in the paper): ratio ``damping`` = 0.005 placed by ``damping_model``:
  ``"assembled"`` (default) on every free-floating mode of the assembled spacecraft at the
  nominal payload mass (classical modal damping, :mod:`.damping`; the usual assumption when no
  data are given), or ``"component"`` on every clamped segment mode, which leaves the assembled
  modes far lighter (~0.04 % on the first bending mode).
* **Modes**: 4 clamped modes per segment plus static augmentation (3 attachment vectors at Q and
  1 patch shape), which keeps the first three assembled frequencies within 1e-5 of the full
  FE model (the first two within 1e-6) with 16 states per segment instead of 66; ``modes =
  None`` keeps all FE modes.
* **Misalignment spec**: 0.08 deg and 17 mm (the paper's "5 arcsec" is a typo, :doc:`/elmo`
  flag 4).
* **Payload**: point mass at the mast tip (J_t = 0). LFR normalization as the paper states it
  (Sec. 2.3: "value 0 indicating the nominal value", payload "expected around 60 kg", range
  [60, 70] kg): ``delta = 0`` at the nominal ``nominal_mass`` = 60 kg and ``delta = 1`` at 70 kg
  (scale 10 kg); ``delta < 0`` (below 60 kg) lies outside the design range and is refused.

Signals of the full system (SI units; hub frame, x along the mast, y lateral).

Inputs:

* ``T_hub``, ``Fx_hub``, ``Fy_hub``: control torque and forces at G.
* ``T_dist_hub``, ``Fx_dist_hub``, ``Fy_dist_hub``: disturbance torque and forces at G (same
  entry point as the controls).
* ``a_dist_hub``: angular-acceleration perturbation [rad/s^2] added to the hub angular
  acceleration *before the attitude integrator*: it reaches ``theta``, ``theta_dot`` and
  ``theta_ddot`` but not the structure, so in closed loop ``a_dist_hub -> theta_ddot`` is the
  output sensitivity ``1 / (1 + G K)`` of the SOTAS template. (An acceleration acting on the
  structure is the torque ``J_h a``: use ``T_dist_hub``.)
* ``T_tip``, ``Fx_tip``, ``Fy_tip``: external wrench on the payload at the mast tip (e.g. the
  paper's thermal torque).
* ``v1`` ... ``vN``: patch voltages [V].
* ``w_mass_x``, ``w_mass_y``: payload-mass LFR channel (``w = delta z``).

Outputs:

* ``theta``, ``theta_dot``: hub angle and rate (the attitude integrator states);
  ``theta_ddot``: hub angular acceleration (including ``a_dist_hub``).
* ``ax_hub``, ``ay_hub``: translational acceleration of G.
* ``y_tip``: tip misalignment, the lateral strain-only displacement of the tip relative to the
  hub line of sight (the hub x axis through P), ``sum_i dy_i + (N - i) L dphi_i``
  (:doc:`/titop`); no rigid-body motion enters it.
* ``ax_tip``, ``ay_tip``, ``atheta_tip``: absolute acceleration of the mast tip.
* ``gc1`` ... ``gcN``: bridged charges ``Q - C_S v`` [C] (no feedthrough);
  ``Q1`` ... ``QN``: total charges [C] (with ``C_S v``).
* ``z_mass_x``, ``z_mass_y``: payload-mass LFR channel.

:meth:`ElmoModel.plant` and :meth:`ElmoModel.strategy_plant` pick w/u/z/y. The hub angle
states ``att.theta`` and ``att.theta_dot`` integrate the hub angular acceleration: the open loop
has the rigid-body **double integrator** (two poles at 0, :attr:`ElmoModel.rigid_states`); all
other poles are the damped flexible modes of the free-floating assembly (the hub translations
are not integrated: they appear only as accelerations). :meth:`ElmoModel.acceleration_system`
gives the model without the integrator.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Sequence

import numpy as np
from scipy.optimize import brentq

from ..errors import ChannelError, ModelError
from ..plants import Plant, PlantParameter
from ..systems import System, connect
from .assembly import Assembly, build_chain
from .channels import make_plant
from .damping import assembled_modes, damper_block, damping_matrix
from .fe import BeamSection, FrameModel
from .piezo import PiezoPatch
from .rigid import (Payload, RigidHub, attitude_integrator, hub_block, kinematic_transport,
                    payload_block)
from .titop import BeamSegment, TitopOptions, titop_segment

__all__ = ["ElmoConfig", "ElmoModel", "build_elmo", "elmo_system", "elmo_plant",
           "calibrate_ei_factor", "mast_section", "elmo_fe_model", "STRATEGIES", "INPUTS",
           "OUTPUTS", "PAPER"]

# ---------------------------------------------------------------- data (paper, Table 1)
SEGMENT_LENGTH = 4.060          # m
SEGMENT_MASS = 2.737            # kg
TUBE_DIAMETER = 0.141           # m
TUBE_THICKNESS = 9.53e-3        # m (average)
MAST_MODULUS = 1.13e9           # Pa (average)
HUB_MASS = 500.0                # kg
HUB_INERTIA = 250.0             # kg m^2
ATTACHMENT = (0.0, 1.0)         # m, P relative to G
PAYLOAD_RANGE = (60.0, 70.0)    # kg
EPS33_PAPER = 1.59e-12          # F/m, as printed (non-physical)
EPS33 = 1.59e-8                 # F/m, used

#: The paper's own figures, for comparison in the summary.
PAPER = {"first_flexible_mode_hz": 0.62, "inertia_G_kgm2": 9800.0, "payload_expected_kg": 60.0,
         "misalignment_deg": 0.08, "tip_budget_m": 0.017, "bandwidth_hz": 0.173,
         "eps33_printed": EPS33_PAPER}

#: Inputs of the full system (``v1..vN`` and the parameter channels are added per model).
INPUTS = ("T_hub", "Fx_hub", "Fy_hub", "T_dist_hub", "Fx_dist_hub", "Fy_dist_hub", "a_dist_hub",
          "T_tip", "Fx_tip", "Fy_tip")
#: Outputs of the full system (``gc1..gcN``, ``Q1..QN`` and the parameter channels added).
OUTPUTS = ("theta", "theta_dot", "theta_ddot", "ax_hub", "ay_hub", "y_tip", "ax_tip", "ay_tip",
           "atheta_tip")
#: Parameter channels of the payload mass.
MASS_INPUTS = ("w_mass_x", "w_mass_y")
MASS_OUTPUTS = ("z_mass_x", "z_mass_y")
#: Default disturbance and performance signals of :meth:`ElmoModel.strategy_plant`.
DEFAULT_W = ("T_tip", "T_dist_hub", "a_dist_hub")
DEFAULT_Z = ("theta_ddot", "y_tip")


def _volts(n: int) -> tuple[str, ...]:
    return tuple(f"v{i + 1}" for i in range(n))


def _charges(n: int) -> tuple[str, ...]:
    return tuple(f"gc{i + 1}" for i in range(n))


#: Controls and measurements of the paper's strategies I-IV (:doc:`/titop`), as
#: functions of the number of segments.
STRATEGIES = {
    "I": lambda n: (("T_hub",), ("theta",)),
    "II": lambda n: (("T_hub",), ("theta", "y_tip")),
    "III": lambda n: (("T_hub",) + _volts(n), ("theta",) + _charges(n)),
    "IV": lambda n: (("T_hub",) + _volts(n), ("theta", "y_tip") + _charges(n)),
}


def mast_section(ei_factor: float = 1.0) -> BeamSection:
    """Smeared section of an ELMO mast segment (thin-wall tube of the table), EI scaled."""
    D, d = TUBE_DIAMETER, TUBE_DIAMETER - 2 * TUBE_THICKNESS
    area = np.pi / 4 * (D**2 - d**2)
    inertia = np.pi / 64 * (D**4 - d**4)
    return BeamSection(MAST_MODULUS * area, ei_factor * MAST_MODULUS * inertia,
                       SEGMENT_MASS / SEGMENT_LENGTH)


@dataclass(frozen=True)
class ElmoConfig:
    """Options of the ELMO model (defaults: module docstring).

    Parameters
    ----------
    segments : int
        Number of mast segments N (>= 1).
    variant : {"tabulated", "calibrated"}
        Mast EI as tabulated, or scaled so that the first free-floating mode is
        ``target_frequency_hz``.
    payload_mass : float
        Payload mass used by the summary and by closed plants [kg]; must lie in ``mass_range``.
    mass_range : (float, float)
        Design range of the payload mass [kg] ([60, 70], the paper's Table 1).
    nominal_mass : float
        Payload mass at ``delta = 0`` [kg] (60, the paper's expected mass); must lie in
        ``mass_range``. The LFR scale is the larger distance to an end of the range, so
        ``delta`` spans ``[-1, 1]`` over ``[nominal - scale, nominal + scale]`` and the design
        range is a sub-interval (``[0, 1]`` by default).
    damping : float
        Modal damping ratio (see ``damping_model``).
    damping_model : {"assembled", "component"}
        Where the damping sits: on the assembled free-floating modes at ``nominal_mass``
        (default) or on the clamped segment modes.
    modes : int or None
        Clamped modes kept per segment (None = all FE modes).
    static_augmentation : bool
        Static augmentation of truncated segment bases.
    elements_per_segment : int
        FE elements per segment (patch ends are added as nodes).
    patch_position : float or sequence of float
        Start abscissa of each segment's patch from the segment root P [m] (one value for all
        segments, or one per segment).
    patch_offset : float
        ``z_p`` [m].
    eps33 : float
        Patch permittivity ``eps33^T`` [F/m].
    patch_stiffness, patch_mass : bool
        Model the patches' own stiffness and mass.
    hub : {"free", "clamped"}
        Free-floating hub (the spacecraft) or clamped hub (cantilevered mast, for analysis).
    target_frequency_hz, calibration_mass : float
        Calibration target and the payload mass at which it is imposed.
    """

    segments: int = 3
    variant: str = "tabulated"
    payload_mass: float = 60.0
    mass_range: tuple[float, float] = PAYLOAD_RANGE
    nominal_mass: float = PAPER["payload_expected_kg"]
    damping: float = 0.005
    damping_model: str = "assembled"
    modes: int | None = 4
    static_augmentation: bool = True
    elements_per_segment: int = 10
    patch_position: float | tuple[float, ...] = 0.0
    patch_offset: float = 0.0715
    eps33: float = EPS33
    patch_stiffness: bool = True
    patch_mass: bool = True
    hub: str = "free"
    target_frequency_hz: float = PAPER["first_flexible_mode_hz"]
    calibration_mass: float = PAPER["payload_expected_kg"]

    def __post_init__(self) -> None:
        if isinstance(self.segments, bool) or int(self.segments) != self.segments:
            raise ModelError(f"ELMO: segments must be an integer, found {self.segments!r}")
        if self.segments < 1:
            raise ModelError(f"ELMO: expected at least one mast segment, found {self.segments}")
        object.__setattr__(self, "segments", int(self.segments))
        if self.variant not in ("tabulated", "calibrated"):
            raise ModelError(f"ELMO: variant must be 'tabulated' or 'calibrated', found "
                             f"{self.variant!r}")
        if self.damping_model not in ("assembled", "component"):
            raise ModelError(f"ELMO: damping_model must be 'assembled' or 'component', found "
                             f"{self.damping_model!r}")
        if self.hub not in ("free", "clamped"):
            raise ModelError(f"ELMO: hub must be 'free' or 'clamped', found {self.hub!r}")
        lo, hi = (float(v) for v in self.mass_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ModelError(f"ELMO: mass range must satisfy 0 < low < high, found [{lo}, {hi}]")
        object.__setattr__(self, "mass_range", (lo, hi))
        m = float(self.payload_mass)
        if not np.isfinite(m) or not lo <= m <= hi:
            raise ModelError(f"ELMO: payload mass {m} kg is outside its declared range "
                             f"[{lo}, {hi}] kg")
        object.__setattr__(self, "payload_mass", m)
        m0 = float(self.nominal_mass)
        if not np.isfinite(m0) or not lo <= m0 <= hi:
            raise ModelError(f"ELMO: nominal payload mass {m0} kg is outside the mass range "
                             f"[{lo}, {hi}] kg")
        object.__setattr__(self, "nominal_mass", m0)
        for name in ("target_frequency_hz", "calibration_mass", "eps33"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise ModelError(f"ELMO: {name} must be positive and finite, found {v}")
        pos = self.patch_position
        pos = (tuple(float(p) for p in pos) if isinstance(pos, (tuple, list, np.ndarray))
               else (float(pos),) * self.segments)
        if len(pos) != self.segments:
            raise ModelError(f"ELMO: expected {self.segments} patch positions, found {len(pos)}")
        object.__setattr__(self, "patch_position", pos)
        TitopOptions(self.modes, self.static_augmentation, self.damping)  # validates
        for k in range(self.segments):   # validates patches against the segment
            self.segment(k, 1.0)

    def patch(self, k: int) -> PiezoPatch:
        """The patch of segment ``k`` (0-based)."""
        return PiezoPatch(self.patch_position[k], offset=self.patch_offset, eps33=self.eps33)

    def segment(self, k: int, ei_factor: float) -> BeamSegment:
        """Segment ``k`` (0-based) with the mast EI scaled by ``ei_factor``."""
        sec = mast_section(ei_factor)
        return BeamSegment(SEGMENT_LENGTH, sec.EA, sec.EI, sec.mass_per_length, (self.patch(k),),
                           self.elements_per_segment, self.patch_stiffness, self.patch_mass)

    @property
    def options(self) -> TitopOptions:
        """TITOP segment options (component damping only in the ``"component"`` model)."""
        return TitopOptions(self.modes, self.static_augmentation,
                            self.damping if self.damping_model == "component" else 0.0)

    @property
    def mass_scale(self) -> float:
        """LFR scale of the payload mass [kg] (``mass = nominal_mass + scale * delta``)."""
        lo, hi = self.mass_range
        return max(hi - self.nominal_mass, self.nominal_mass - lo)

    @property
    def mast_length(self) -> float:
        return self.segments * SEGMENT_LENGTH


# ---------------------------------------------------------------- monolithic FE and calibration
def elmo_fe_model(config: ElmoConfig, ei_factor: float, payload_mass: float, *,
                  clamped: bool = False) -> tuple[FrameModel, int]:
    """Monolithic FE model of ELMO (no component modes); returns ``(model, tip node)``."""
    fm = FrameModel()
    g = fm.add_rigid_body(HUB_MASS, HUB_INERTIA, (0.0, 0.0))
    node = fm.add_node(ATTACHMENT)
    fm.link(node, g)
    if clamped:
        fm.fix(g)
    for k in range(config.segments):
        node = fm.add_beam(node, 0.0, config.segment(k, ei_factor).mesh())[-1]
    fm.add_mass(node, np.diag([payload_mass, payload_mass, 0.0]))
    return fm, node


def _first_frequency(config: ElmoConfig, factor: float, mass: float) -> float:
    fm, _ = elmo_fe_model(config, factor, mass)
    f, n_rigid = fm.frequencies(count=4)
    if n_rigid != 3:  # pragma: no cover - guards the model
        raise ModelError(f"ELMO FE model: expected 3 rigid modes, found {n_rigid}")
    return float(f[0])


@lru_cache(maxsize=32)
def _calibrate(config: ElmoConfig) -> float:
    target, mass = config.target_frequency_hz, config.calibration_mass
    f1 = _first_frequency(config, 1.0, mass)
    guess = (target / f1) ** 2
    lo, hi = guess / 1.25, guess * 1.25

    def g(x: float) -> float:
        return _first_frequency(config, x, mass) - target

    glo, ghi = g(lo), g(hi)
    for _ in range(30):
        if glo < 0 < ghi:
            break
        if glo >= 0:
            lo, glo = lo / 2, g(lo / 2)
        if ghi <= 0:
            hi, ghi = hi * 2, g(hi * 2)
    else:
        raise ModelError(f"ELMO calibration: no EI factor brackets {target} Hz "
                         f"(tabulated f1 = {f1:.4g} Hz)")
    return float(brentq(g, lo, hi, xtol=1e-14, rtol=1e-12, maxiter=100))


def calibrate_ei_factor(config: ElmoConfig) -> float:
    """EI factor giving the first free-floating flexible mode ``config.target_frequency_hz``.

    Solved with Brent's method on the undamped monolithic FE model (all FE DOFs, hub free,
    payload ``config.calibration_mass``, patches as configured). The mast segments' EI is
    scaled; the patches' own stiffness is not. Cached per configuration.
    """
    key = replace(config, variant="tabulated", payload_mass=config.mass_range[0], hub="free",
                  damping=0.0, damping_model="component", modes=None)
    return _calibrate(key)


# ---------------------------------------------------------------- assembly
def _segments(config: ElmoConfig, ei_factor: float, modal_force: bool):
    return [titop_segment(config.segment(k, ei_factor), config.options, f"seg{k + 1}",
                          modal_force=modal_force) for k in range(config.segments)]


def _chain(config: ElmoConfig, ei_factor: float, *, lfr: bool, payload_mass: float, hub: str,
           modal_force: bool) -> tuple[Assembly, list]:
    segs = _segments(config, ei_factor, modal_force)
    pay = payload_block(Payload(payload_mass), "payload",
                        mass_range=config.mass_range if lfr else None,
                        nominal=config.nominal_mass, scale=config.mass_scale)
    asm = build_chain(hub_block(RigidHub(HUB_MASS, HUB_INERTIA, (ATTACHMENT,)), "hub",
                                clamped=(hub == "clamped")), segs, pay, name="elmo")
    return asm, segs


def _modal_ports(segs) -> tuple[list[str], list[str], list[str], list[str], np.ndarray]:
    """States ``Omega eta``, ``eta'``, modal-force inputs and rate outputs of all segments."""
    disp, vel, forces, rates, om = [], [], [], [], []
    for seg in segs:
        md = seg.metadata["modal"]
        nm = seg.system.name
        for i in range(md.n_modes):
            disp.append(f"{nm}.weta{i + 1}")
            vel.append(f"{nm}.eta{i + 1}_dot")
            forces.append(f"{nm}.f{i + 1}")
            rates.append(f"{nm}.rate{i + 1}")
        om.extend(md.omega)
    return disp, vel, forces, rates, np.array(om)


@lru_cache(maxsize=16)
def _assembled_damping(config: ElmoConfig, ei_factor: float) -> np.ndarray:
    """Damping matrix ``C_a`` of the assembled modes at the nominal mass (:mod:`.damping`)."""
    asm, segs = _chain(config, ei_factor, lfr=False, payload_mass=config.nominal_mass,
                       hub=config.hub, modal_force=True)
    disp, vel, forces, rates, om = _modal_ports(segs)
    und = asm.build({f: f for f in forces}, {r: r for r in rates}, name="elmo_undamped")
    modes = assembled_modes(und, disp, vel, forces, om)
    C = damping_matrix(modes, config.damping)
    C.setflags(write=False)
    return C


def _assemble(config: ElmoConfig, ei_factor: float, *, lfr: bool, payload_mass: float,
              hub: str) -> System:
    N = config.segments
    assembled = config.damping_model == "assembled" and config.damping > 0
    asm, segs = _chain(config, ei_factor, lfr=lfr, payload_mass=payload_mass, hub=hub,
                       modal_force=assembled)
    if assembled:
        _, _, forces, rates, _ = _modal_ports(segs)
        block, links = damper_block(_assembled_damping(replace(config, hub=hub), ei_factor),
                                    rates, forces)
        asm.add(block)
        for out, inp in links:
            asm.link(out, inp)
    asm.add(attitude_integrator("att"))
    asm.link("hub.a_G[t]", "att.alpha")
    tip = f"seg{N}"
    ins: dict[str, object] = {
        "T_hub": "hub.W_ext[t]", "Fx_hub": "hub.W_ext[x]", "Fy_hub": "hub.W_ext[y]",
        "T_dist_hub": "hub.W_ext[t]", "Fx_dist_hub": "hub.W_ext[x]",
        "Fy_dist_hub": "hub.W_ext[y]", "a_dist_hub": "att.alpha",
        "T_tip": "payload.W_ext[t]", "Fx_tip": "payload.W_ext[x]", "Fy_tip": "payload.W_ext[y]",
    }
    for k in range(N):
        ins[f"v{k + 1}"] = f"seg{k + 1}.v1"
    rel = asm.relative_displacement(f"{tip}.Q")
    outs: dict[str, object] = {
        "theta": "att.theta", "theta_dot": "att.theta_dot", "theta_ddot": "att.theta_ddot",
        "ax_hub": "hub.a_G[x]", "ay_hub": "hub.a_G[y]", "y_tip": rel[1],
        "ax_tip": f"{tip}.a_Q[x]", "ay_tip": f"{tip}.a_Q[y]", "atheta_tip": f"{tip}.a_Q[t]",
    }
    for k in range(N):
        outs[f"gc{k + 1}"] = f"seg{k + 1}.gc1"
    for k in range(N):
        outs[f"Q{k + 1}"] = f"seg{k + 1}.Q1"
    if lfr:
        ins.update({MASS_INPUTS[0]: "payload.w_m[x]", MASS_INPUTS[1]: "payload.w_m[y]"})
        outs.update({MASS_OUTPUTS[0]: "payload.z_m[x]", MASS_OUTPUTS[1]: "payload.z_m[y]"})
    return asm.build(ins, outs, name="elmo")  # type: ignore[arg-type]


def _inverse_dynamics(config: ElmoConfig, ei_factor: float, payload_mass: float) -> System:
    """``a_G -> W_G``: the wrench needed at G to impose the hub acceleration (:doc:`/titop`)."""
    N = config.segments
    segs = [titop_segment(config.segment(k, ei_factor), config.options, f"seg{k + 1}")
            for k in range(N)]
    root = segs[0]
    asm = Assembly("elmo_inverse")
    asm.add(root)
    parent = "seg1.Q"
    for s in segs[1:]:
        asm.add(s)
        asm.connect(parent, f"{s.name}.P")
        parent = f"{s.name}.Q"
    asm.add(payload_block(Payload(payload_mass), "payload"))
    asm.connect(parent, "payload.P")
    hubD = np.diag([HUB_MASS, HUB_MASS, HUB_INERTIA])
    axes = ("x", "y", "t")
    asm.add(System([], [], [], hubD, [f"hubm.a[{a}]" for a in axes],
                   [f"hubm.W[{a}]" for a in axes], [], "hubm"))
    tau = kinematic_transport(ATTACHMENT)
    ins = {f"a_G[{axes[j]}]": {**{f"seg1.a_P[{axes[i]}]": tau[i, j] for i in range(3)},
                               f"hubm.a[{axes[j]}]": 1.0} for j in range(3)}
    outs = {f"W_G[{axes[i]}]": {**{f"seg1.W_P[{axes[k]}]": -tau[k, i] for k in range(3)},
                                f"hubm.W[{axes[i]}]": 1.0} for i in range(3)}
    return asm.build(ins, outs, name="elmo_inverse_dynamics")


@dataclass(frozen=True, eq=False)
class ElmoModel:
    """An assembled ELMO model (build it with :func:`build_elmo`).

    Attributes
    ----------
    config : ElmoConfig
    system : System
        Full system with every signal; payload-mass channels open (``delta = 0`` is the
        nominal mass ``(lo + hi) / 2``).
    parameter : PlantParameter
        ``payload_mass``: nominal 65 kg, scale 5 kg, channels ``w_mass_[xy]``/``z_mass_[xy]``
        (``delta`` repeated twice, :doc:`/titop`).
    ei_factor : float
        Mast EI factor (1 for ``tabulated``).
    """

    config: ElmoConfig
    system: System
    parameter: PlantParameter
    ei_factor: float

    @property
    def segments(self) -> int:
        return self.config.segments

    @property
    def voltages(self) -> tuple[str, ...]:
        return _volts(self.segments)

    @property
    def charges(self) -> tuple[str, ...]:
        return _charges(self.segments)

    @property
    def rigid_states(self) -> tuple[str, ...]:
        """The two states of the rigid-body double integrator (hub angle and rate)."""
        return ("att.theta", "att.theta_dot")

    def _mass(self, payload_mass: float | None) -> float:
        m = self.config.payload_mass if payload_mass is None else float(payload_mass)
        lo, hi = self.config.mass_range
        if not (np.isfinite(m) and lo <= m <= hi):
            raise ModelError(f"ELMO: payload mass {m} kg is outside its declared range "
                             f"[{lo}, {hi}] kg")
        return m

    def closed_system(self, payload_mass: float | None = None) -> System:
        """The full system with the mass parameter closed (upper LFT) at ``payload_mass``."""
        delta = self.parameter.to_delta(self._mass(payload_mass))
        return connect(self.system, self.parameter.block(delta), name="elmo")

    def direct_system(self, payload_mass: float | None = None) -> System:
        """The same model rebuilt directly with a fixed payload mass (no LFR channels)."""
        return _assemble(self.config, self.ei_factor, lfr=False,
                         payload_mass=self._mass(payload_mass), hub=self.config.hub)

    def acceleration_system(self, payload_mass: float | None = None) -> System:
        """The closed system without the attitude integrator (no theta, theta_dot).

        All its poles are the damped flexible modes: the rigid-body double integrator is
        exactly the pair of states :attr:`rigid_states`, which no other state depends on.
        """
        full = self.closed_system(payload_mass)
        keep = [i for i, s in enumerate(full.states) if s not in self.rigid_states]
        drop = [i for i, s in enumerate(full.states) if s in self.rigid_states]
        if np.any(full.A[np.ix_(keep, drop)]):  # pragma: no cover - structural property
            raise ModelError("ELMO: flexible states depend on the attitude states")
        outs = [i for i, n in enumerate(full.outputs) if n not in ("theta", "theta_dot")]
        return System(full.A[np.ix_(keep, keep)], full.B[keep, :], full.C[np.ix_(outs, keep)],
                      full.D[outs, :], full.inputs, [full.outputs[i] for i in outs],
                      [full.states[i] for i in keep], "elmo_acc")

    def inverse_dynamics(self, payload_mass: float | None = None) -> System:
        """``a_G[x|y|t] -> W_G[x|y|t]``: inverse dynamics of the whole spacecraft at G."""
        return _inverse_dynamics(self.config, self.ei_factor, self._mass(payload_mass))

    def rigid_mass_matrix(self, payload_mass: float | None = None) -> np.ndarray:
        """DC inverse dynamics at G, ``[x, y, theta]`` (the rigid mass matrix)."""
        M = self.inverse_dynamics(payload_mass).dcgain()
        return 0.5 * (M + M.T)

    def flexible_frequencies(self, payload_mass: float | None = None) -> np.ndarray:
        """Natural frequencies ``|lambda| / 2 pi`` [Hz] of the flexible poles, ascending."""
        lam = np.linalg.eigvals(self.acceleration_system(payload_mass).A)
        return np.sort(np.abs(lam[lam.imag > 0])) / (2 * np.pi)

    def plant(self, w: Sequence[str], u: Sequence[str], z: Sequence[str], y: Sequence[str], *,
              lfr: bool = True, payload_mass: float | None = None) -> Plant:
        """A :class:`Plant` on chosen signals (:func:`~.channels.make_plant` rules).

        With ``lfr=True`` the payload-mass channels are kept open as ``w_delta``/``z_delta``
        (parameter ``payload_mass``); ``payload_mass`` must then be None. With ``lfr=False``
        the parameter is closed at ``payload_mass`` (default ``config.payload_mass``).
        """
        meta = {"model": "ELMO", "variant": self.config.variant, "segments": self.segments,
                "ei_factor": self.ei_factor}
        if lfr:
            if payload_mass is not None:
                raise ChannelError("ELMO plant: give payload_mass only with lfr=False (with the "
                                   "LFR open the mass is the parameter payload_mass)")
            return make_plant(self.system, w=w, u=u, z=z, y=y, parameters=(self.parameter,),
                              name="elmo", metadata=meta)
        m = self._mass(payload_mass)
        meta["payload_mass"] = m
        return make_plant(self.closed_system(m), w=w, u=u, z=z, y=y, name="elmo", metadata=meta)

    def strategy_plant(self, strategy: str, *, w: Sequence[str] = DEFAULT_W,
                       z: Sequence[str] = DEFAULT_Z, lfr: bool = True,
                       payload_mass: float | None = None) -> Plant:
        """The plant of strategy I, II, III or IV (controls/measurements of ``STRATEGIES``)."""
        if strategy not in STRATEGIES:
            raise ChannelError(f"ELMO: unknown strategy {strategy!r}; expected one of "
                               f"{list(STRATEGIES)}")
        u, y = STRATEGIES[strategy](self.segments)
        p = self.plant(w, u, z, y, lfr=lfr, payload_mass=payload_mass)
        return Plant(p.system, p.w, p.u, p.z, p.y, p.w_delta, p.z_delta, p.parameters,
                     {**p.metadata, "strategy": strategy})



def build_elmo(config: ElmoConfig | None = None, **options) -> ElmoModel:
    """Build the ELMO model.

    Parameters
    ----------
    config : ElmoConfig, optional
        Options; keyword arguments override its fields (``build_elmo(segments=5)``).

    Raises
    ------
    ModelError
        Invalid options (zero segments, mass outside its range, patch outside its segment, ...).
    """
    if config is None:
        config = ElmoConfig(**options)
    elif options:
        config = replace(config, **options)
    factor = 1.0 if config.variant == "tabulated" else calibrate_ei_factor(config)
    system = _assemble(config, factor, lfr=True, payload_mass=config.payload_mass, hub=config.hub)
    param = PlantParameter("payload_mass", config.nominal_mass, config.mass_scale, MASS_INPUTS,
                           MASS_OUTPUTS, "kg")
    return ElmoModel(config, system, param, factor)


def elmo_system(config: ElmoConfig | None = None, **options) -> System:
    """The full ELMO system (all signals, payload-mass channels open)."""
    return build_elmo(config, **options).system


def elmo_plant(config: ElmoConfig | None = None, *, w: Sequence[str], u: Sequence[str],
               z: Sequence[str], y: Sequence[str], lfr: bool = True, **options) -> Plant:
    """Build ELMO and return the plant on the chosen signals (see :meth:`ElmoModel.plant`)."""
    model = build_elmo(config, **options)
    return model.plant(w, u, z, y, lfr=lfr, payload_mass=None if lfr else
                       model.config.payload_mass)
