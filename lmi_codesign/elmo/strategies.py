"""The four ELMO control strategies of Perez et al. (2016) as ready tuning configurations.

Reference: J. A. Perez, C. Pittet, D. Alazard, T. Loquen, "Integrated control/structure design
of a large space structure using structured H-infinity control", IFAC-PapersOnLine 49(17), 2016,
Section 3.3 (strategies I-IV) and Section 2.3 (requirements, eqs. 2-5).

Strategies (controls <- measurements):

* **I**   ``M_G = PID(s) theta``;
* **II**  ``M_G = PID(s) theta + PD(s) y``;
* **III** ``M_G = PID(s) theta``, ``v_i = PD_i(s) g_ci`` (one PD per segment);
* **IV**  ``M_G = PID(s) theta + PD(s) y``, ``v_i = PD_i(s) g_ci + PI_i(s) y``.

Each configuration also tunes the payload-mass parameter ``delta`` (the augmented controller
``K = diag(C(s), delta I)`` of the paper's Fig. 1) unless the mass is fixed.

Requirements (all normalized so that 1 means met; the tuning objective is their max,
the paper's gamma_perf):

* ``hub`` -- SOTAS template on the hub acceleration sensitivity (paper eq. 2):
  ``W_z S`` from an angular-acceleration perturbation ``a_dist_hub`` (added to the measured hub
  acceleration) to ``theta_ddot + 2 xi w theta_dot + w^2 theta``, ``w = 2 pi 0.173`` rad/s.
  The template damping ``xi`` is not given by the paper; default **0.7** (a well-damped
  second-order closed loop; ELMO.md uses the same value for its lower bound).
* ``tip`` -- the same template transported to the payload (paper eq. 3), ``phi_GP^+ W_zG``
  applied to the tip's transverse motion in the hub frame: ``a_P = L theta_ddot + y''``,
  ``v_P = L theta_dot + y'``, ``p_P = L theta + y`` with ``L`` the mast length (the tip's lever
  arm about G, ``phi_GP = L``) and ``y`` the misalignment. For a rigid spacecraft this channel
  equals the hub channel, so any excess measures the mast's flexible motion.
* ``max_payload_mass`` -- the paper's ``W_Delta`` channel ``w_Delta (1 - delta)`` (eq. 5) with
  the mass normalized over [60, 70] kg (``delta = 0`` is 65 kg); default ``w_Delta = 1``,
  the paper's ``min(1 - Delta) <= 1``.
* ``rolloff`` -- controller roll-off ``|| W_C K S ||`` from hub-angle noise to the hub torque
  (paper's ``W_C``, against spill-over of neglected modes): the gain from angle noise to
  torque must fall below ``rolloff_gain`` (in units of ``J_G w^2``, the rigid-body stiffness
  of the template) above ``rolloff_hz``. The piezo loops are collocated (charge -> voltage on
  the same patch) and get no roll-off channel.

Signal units of the design plants (scaled so that all tuned gains are of order one; the
closed-loop norms do not depend on this choice): hub torque in units of ``TORQUE_UNIT`` = 1e4
N m, misalignment ``y_tip`` in mm, piezo charges in nC, voltages in V, hub angle in rad. The
hub-torque law on the misalignment (``PD(s) y`` of strategies II and IV) reads ``y_tip_m``, the
same misalignment in metres: its gains are then of the order of the hub PID's divided by the
mast length (``y ~ L theta``). In mm they were ~1e-5 beside PID gains ~0.1, and the local
optimizer, which steps in the raw parameters, needed hundreds of iterations to move them
(strategy II stalled at the iteration cap far from its local minimum).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..errors import ChannelError, StructureError
from ..plants import Plant
from ..requirements import ControllerRollOff, ParameterMaximization, SotasTemplate, highpass_weight
from ..systems import System
from ..tunable import PD, PID, ControllerStructure, PlantParameterBlock
from ..tunable.multi import SharedPI

__all__ = ["STRATEGY_NAMES", "PAPER_TABLE2", "ElmoDesignOptions", "StrategyConfig",
           "strategy_config", "augmented_system", "TORQUE_UNIT", "Y_UNIT", "CHARGE_UNIT",
           "embed_theta"]

STRATEGY_NAMES = ("I", "II", "III", "IV")

#: The paper's Table 2 (gamma_perf, max Mt in kg).
PAPER_TABLE2 = {"I": (1.3797, 60.82), "II": (2.4231, 60.0), "III": (1.0088, 63.94),
                "IV": (1.1726, 69.34)}

TORQUE_UNIT = 1.0e4   # N m per design-plant unit of T_hub
Y_UNIT = 1.0e-3       # m per design-plant unit of y_tip (mm)
CHARGE_UNIT = 1.0e-9  # C per design-plant unit of gc_i (nC)


@dataclass(frozen=True)
class ElmoDesignOptions:
    """Options shared by the four strategies (defaults documented in the module docstring).

    Parameters
    ----------
    bandwidth_hz : float
        Template bandwidth ``w / 2 pi`` [0.173 Hz, paper].
    xi : float
        Template damping ratio [0.7, our choice; the paper gives none].
    tip_template : bool
        Include the template transported to the tip [True].
    mass_weight : float
        ``w_Delta`` of the mass-maximization channel [1.0, paper eq. 5].
    tune_mass : bool
        Tune the payload mass (single co-design formulation) [True]; False closes the
        parameter at ``payload_mass``.
    payload_mass : float
        Mass [kg] used when the mass is not tuned, and the start of the tuned mass [60 kg].
    rolloff : bool
        Include the controller roll-off channel [True].
    rolloff_hz : float
        Roll-off corner frequency [2 Hz, below the second flexible mode 2.1/2.9 Hz].
    rolloff_gain : float
        High-frequency limit of the angle-noise-to-torque gain, in units of ``J_G w^2``
        [10].
    pid_tau, pd_tau : float
        Derivative filter time constants [s] (fixed) [0.2 s and 0.05 s].
    min_integral : float
        Lower bound of the hub PID's integral gain ``|ki|`` as a fraction of the rigid-body
        start's ``ki0 = 0.1 w kp0`` [0.01]: keeps the integrator pole at about
        ``-1e-3 w`` rad/s or faster, so the designs are not marginally stable (a loop with
        ``ki -> 0`` has a near-cancelled pole at 0 that no bounded-real certificate verifies).
    """

    bandwidth_hz: float = 0.173
    xi: float = 0.7
    tip_template: bool = True
    mass_weight: float = 1.0
    tune_mass: bool = True
    payload_mass: float = 60.0
    rolloff: bool = True
    rolloff_hz: float = 2.0
    rolloff_gain: float = 10.0
    pid_tau: float = 0.2
    pd_tau: float = 0.05
    min_integral: float = 0.01

    def __post_init__(self) -> None:
        for name in ("bandwidth_hz", "xi", "mass_weight", "rolloff_hz", "rolloff_gain",
                     "pid_tau", "pd_tau", "payload_mass", "min_integral"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise StructureError(f"ELMO design options: {name} must be positive and finite,"
                                     f" found {getattr(self, name)!r}")
            object.__setattr__(self, name, v)

    @property
    def omega(self) -> float:
        return 2.0 * np.pi * self.bandwidth_hz


def _derivatives(sys: System, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(C_v, D_v, C_a, D_a)`` of the first and second derivative of output ``name``.

    Requires the output to have no feedthrough and ``C B = 0`` (a position output of a
    mechanical model): then ``y' = C A x`` and ``y'' = C A^2 x + C A B u`` exactly.
    """
    i = sys.output_index([name])[0]
    c, d = sys.C[i], sys.D[i]
    cb = c @ sys.B
    scale = max(np.abs(c).max() * np.abs(sys.B).max(), 1e-300)
    if np.abs(d).max() > 0 or np.abs(cb).max() > 1e-12 * scale:
        raise ChannelError(f"ELMO: output {name!r} is not a position output (feedthrough "
                           f"{np.abs(d).max():.3g}, C B {np.abs(cb).max():.3g}); its derivatives "
                           "are not outputs of the model")
    ca = c @ sys.A
    return ca, np.zeros_like(d), ca @ sys.A, ca @ sys.B


def augmented_system(model, options: ElmoDesignOptions | None = None) -> System:
    """The model's full system, scaled to design units, with the tip template signals added.

    Added outputs: ``tip_pos = L theta + y``, ``tip_vel``, ``tip_acc`` (m, m/s, m/s^2, physical
    units) and ``y_tip_m`` (the misalignment in m, read by the hub-torque law ``PD(s) y``).
    ``T_hub`` is scaled to ``TORQUE_UNIT``, ``y_tip`` to mm, ``gc_i`` to nC (see the module
    docstring).
    """
    sys = model.system
    L = model.config.mast_length
    cv, dv, ca, da = _derivatives(sys, "y_tip")
    it, itd, itdd = sys.output_index(["theta", "theta_dot", "theta_ddot"])
    iy = sys.output_index(["y_tip"])[0]
    C_new = np.vstack([L * sys.C[it] + sys.C[iy], L * sys.C[itd] + cv, L * sys.C[itdd] + ca,
                       sys.C[iy]])
    D_new = np.vstack([L * sys.D[it] + sys.D[iy], L * sys.D[itd] + dv, L * sys.D[itdd] + da,
                       sys.D[iy]])
    C = np.vstack([sys.C, C_new])
    D = np.vstack([sys.D, D_new])
    outs = list(sys.outputs) + ["tip_pos", "tip_vel", "tip_acc", "y_tip_m"]
    B = np.array(sys.B, dtype=float)
    D = np.array(D, dtype=float)
    C = np.array(C, dtype=float)
    jt = sys.input_index(["T_hub"])[0]
    B[:, jt] *= TORQUE_UNIT
    D[:, jt] *= TORQUE_UNIT
    C[iy] /= Y_UNIT
    D[iy] /= Y_UNIT
    for k in range(model.segments):
        i = sys.output_index([f"gc{k + 1}"])[0]
        C[i] /= CHARGE_UNIT
        D[i] /= CHARGE_UNIT
    return System(sys.A, B, C, D, sys.inputs, outs, sys.states, "elmo_design")


def _blocks(strategy: str, n: int, options: ElmoDesignOptions, J: float,
            rigid_gains: bool, mast_length: float = 1.0) -> list:
    w, xi = options.omega, options.xi
    # rigid-body PD start: J theta'' = -(kp + kd s) theta matches the template's poles
    kp0 = J * w * w / TORQUE_UNIT
    kd0 = 2 * xi * w * J / TORQUE_UNIT
    ki0 = 0.1 * w * kp0
    s_pid = {"kp": kp0, "ki": ki0, "kd": kd0}
    # integral gain bounded away from 0: with ki -> 0 the integrator becomes a closed-loop pole
    # at ~ -ki/kp -> 0, almost cancelled (the norm stays finite, so the search drifts there)
    # but the loop is then marginal and no bounded-real certificate can be verified
    ki_max = -options.min_integral * ki0
    blocks = [PID("pid_theta", ("theta",), ("T_hub",), tau=options.pid_tau,
                  initial_values={"kp": -kp0, "ki": -ki0, "kd": -kd0} if rigid_gains else None,
                  bounds={"ki": (-math.inf, ki_max)},
                  scale={k: v for k, v in s_pid.items()})]
    if strategy in ("II", "IV"):
        # y in metres: y ~ L theta, so the gains are of the order of the PID's divided by L
        blocks.append(PD("pd_y", ("y_tip_m",), ("T_hub",), tau=options.pd_tau,
                         scale={"kp": 0.1 * kp0 / mast_length, "kd": 0.1 * kd0 / mast_length}))
    if strategy in ("III", "IV"):
        for k in range(n):
            blocks.append(PD(f"pd_gc{k + 1}", (f"gc{k + 1}",), (f"v{k + 1}",), tau=options.pd_tau,
                             scale={"kp": 1.0, "kd": 1.0}))
    if strategy == "IV":
        # v_i = PI_i(s) y for every segment: one shared integrator (N separate PI blocks on the
        # same y would leave N - 1 uncontrollable integrator modes at s = 0, see SharedPI)
        blocks.append(SharedPI("pi_y", ("y_tip",), tuple(f"v{k + 1}" for k in range(n)),
                               scale=1.0))
    return blocks


@dataclass(frozen=True, eq=False)
class StrategyConfig:
    """A ready tuning configuration of one strategy.

    Attributes
    ----------
    strategy : str
    model : ElmoModel
    options : ElmoDesignOptions
    plant : Plant
        Design plant (design units), payload-mass channels open when the mass is tuned.
    structure : ControllerStructure
    requirements : tuple of Requirement
    fixed_parameters : dict
        ``{"payload_mass": kg}`` when the mass is not tuned.
    """

    strategy: str
    model: object
    options: ElmoDesignOptions
    plant: Plant
    structure: ControllerStructure
    requirements: tuple
    fixed_parameters: dict = field(default_factory=dict)
    reduced_hz: float | None = None

    def problem(self):
        """The :class:`~lmi_codesign.synthesis.problem.TuningProblem` of this configuration."""
        from ..synthesis.problem import TuningProblem

        return TuningProblem(self.plant, self.structure, self.requirements,
                             fixed_parameters=self.fixed_parameters or None,
                             name=f"elmo-{self.strategy}")

    def with_mass(self, mass: float) -> "StrategyConfig":
        """The same strategy with the payload mass fixed at ``mass`` kg (not tuned)."""
        return strategy_config(self.strategy, self.model,
                               replace(self.options, tune_mass=False, payload_mass=float(mass)),
                               reduced_hz=self.reduced_hz)

    def full(self) -> "StrategyConfig":
        """The same configuration on the full model (for evaluation and certification)."""
        return strategy_config(self.strategy, self.model, self.options)

    def mass_of(self, theta: Sequence[float]) -> float:
        """Payload mass [kg] of a parameter vector (the fixed mass when not tuned)."""
        if not self.options.tune_mass:
            return float(self.options.payload_mass)
        i = self.structure.parameter_names.index("payload_mass.delta")
        return float(self.model.parameter.to_value(float(theta[i])))


def strategy_config(strategy: str, model, options: ElmoDesignOptions | None = None, *,
                    reduced_hz: float | None = None) -> StrategyConfig:
    """Build the tuning configuration of strategy I, II, III or IV on an ELMO model.

    Parameters
    ----------
    strategy : {"I", "II", "III", "IV"}
    model : ElmoModel
        From :func:`lmi_codesign.models.build_elmo`.
    options : ElmoDesignOptions, optional
    reduced_hz : float, optional
        Build the design plant on a modal truncation of the model keeping the flexible modes up
        to this frequency (:func:`~lmi_codesign.elmo.reduce.modal_truncation`), for a cheap
        search. The kinematic relations of the template signals then hold only approximately
        and are not checked. None (default): the full model.

    Raises
    ------
    StructureError
        Unknown strategy, or a payload mass outside the model's range.
    """
    if strategy not in STRATEGY_NAMES:
        raise StructureError(f"ELMO: unknown strategy {strategy!r}; expected one of "
                             f"{list(STRATEGY_NAMES)}")
    opts = options or ElmoDesignOptions()
    lo, hi = model.config.mass_range
    if not lo <= opts.payload_mass <= hi:
        raise StructureError(f"ELMO: payload mass {opts.payload_mass} kg is outside the model's "
                             f"range [{lo}, {hi}] kg")
    n = model.segments
    sys = augmented_system(model, opts)
    if reduced_hz is not None:
        from .reduce import modal_truncation

        sys = modal_truncation(sys, model.rigid_states, reduced_hz)
    u, y = _strategy_signals(strategy, n)
    z = ["theta_ddot", "theta_dot", "tip_acc", "tip_vel", "tip_pos"]
    w = ["a_dist_hub"]
    from ..models import make_plant

    plant = make_plant(sys, w=w, u=u, z=z, y=y, parameters=(model.parameter,),
                       name=f"elmo-{strategy}", metadata={"strategy": strategy,
                                                          "variant": model.config.variant})
    J = float(model.rigid_mass_matrix(opts.payload_mass)[2, 2])
    blocks = _blocks(strategy, n, opts, J, rigid_gains=True,
                     mast_length=float(model.config.mast_length))
    fixed = {}
    if opts.tune_mass:
        d0 = float(np.clip(model.parameter.to_delta(opts.payload_mass), -1.0, 1.0))
        blocks.append(PlantParameterBlock(model.parameter, initial=d0))
    else:
        fixed = {"payload_mass": opts.payload_mass}
    structure = ControllerStructure(blocks)
    hub = SotasTemplate(("theta_ddot",), ("theta_dot",), ("theta",), ("a_dist_hub",),
                        opts.omega, opts.xi, check_kinematics=reduced_hz is None, name="hub")
    reqs: list = [hub]
    if opts.tip_template:
        L = model.config.mast_length
        reqs.append(hub.transported_to([[L]], ("tip_acc",), ("tip_vel",), ("tip_pos",),
                                       name="tip"))
    if opts.tune_mass:
        reqs.append(ParameterMaximization("payload_mass", weight=opts.mass_weight,
                                          name="max_payload_mass"))
    if opts.rolloff:
        kref = J * opts.omega ** 2 / TORQUE_UNIT * opts.rolloff_gain
        W = highpass_weight(2 * np.pi * opts.rolloff_hz, low_gain=0.1, high_gain=10.0)
        # |W(j inf)| = 10: W / (10 kref) bounds |K S| by kref at high frequency (10 kref at
        # the corner, 100 kref at low frequency)
        Wn = System(W.A, W.B, W.C / (10.0 * kref), W.D / (10.0 * kref))
        reqs.append(ControllerRollOff(Wn, inputs=("theta",), outputs=("T_hub",),
                                      name="rolloff"))
    return StrategyConfig(strategy, model, opts, plant, structure, tuple(reqs), fixed,
                          reduced_hz)


def _strategy_signals(strategy: str, n: int) -> tuple[list[str], list[str]]:
    volts = [f"v{i + 1}" for i in range(n)]
    charges = [f"gc{i + 1}" for i in range(n)]
    return {"I": (["T_hub"], ["theta"]),
            "II": (["T_hub"], ["theta", "y_tip_m"]),
            "III": (["T_hub"] + volts, ["theta"] + charges),
            "IV": (["T_hub"] + volts, ["theta", "y_tip_m", "y_tip"] + charges)}[strategy]


def embed_theta(source: StrategyConfig, theta: Sequence[float], target: StrategyConfig
                ) -> np.ndarray:
    """Map a parameter vector of a simpler strategy into a richer one (missing gains = 0).

    Strategy II contains I (``PD(y) = 0``) and IV contains III (``PD(y) = 0, PI(y) = 0``);
    parameters are matched by name, the others start at 0 (their blocks then contribute
    nothing), so the embedded design has exactly the same closed loops.
    """
    vals = source.structure.values(theta)
    out = np.zeros(target.structure.n_parameters)
    for i, name in enumerate(target.structure.parameter_names):
        out[i] = vals.get(name, 0.0)
    return out
