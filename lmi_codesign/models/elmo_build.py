"""Building the ELMO model: the monolithic FE model, the EI calibration, the TITOP assembly.

The damping of the assembled modes (``damping_model="assembled"``) is computed on a first,
undamped assembly at the nominal payload mass and closed as a static damper block
(:mod:`lmi_codesign.models.damping`).
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from ..errors import ModelError
from ..systems import System
from .assembly import Assembly, build_chain
from .damping import assembled_modes, damper_block, damping_matrix
from .elmo_config import (ATTACHMENT, HUB_INERTIA, HUB_MASS, MASS_INPUTS, MASS_OUTPUTS,
                          ElmoConfig)
from .fe import FrameModel
from .rigid import (Payload, RigidHub, attitude_integrator, hub_block, kinematic_transport,
                    payload_block)
from .titop import titop_segment
from .tolerances import CALIBRATION_RTOL, CALIBRATION_XTOL

__all__ = ["elmo_fe_model", "calibrate_ei_factor", "assemble", "inverse_dynamics"]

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
    return float(brentq(g, lo, hi, xtol=CALIBRATION_XTOL, rtol=CALIBRATION_RTOL,
                        maxiter=100))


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


def assemble(config: ElmoConfig, ei_factor: float, *, lfr: bool, payload_mass: float,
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


def inverse_dynamics(config: ElmoConfig, ei_factor: float, payload_mass: float) -> System:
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
