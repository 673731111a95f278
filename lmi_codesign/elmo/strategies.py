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

Requirements (formulation v2; every channel normalized so that 1 means met; the equations,
defaults and the choices the paper leaves open are listed in the documentation's ELMO
formulation page):

* ``hub`` -- SOTAS template on the hub acceleration sensitivity (paper eq. 2):
  ``W_z S`` from an angular-acceleration perturbation ``a_dist_hub`` (added to the measured hub
  acceleration) to ``theta_ddot + 2 xi w theta_dot + w^2 theta``, ``w = 2 pi 0.173`` rad/s.
  The template damping ``xi`` is not given by the paper; default **0.7** (a well-damped
  second-order closed loop).
* ``tip`` -- the same template transported to the payload (paper eq. 3), ``phi_GP^+ W_zG``
  applied to the tip's transverse motion in the hub frame: ``a_P = L theta_ddot + y''``,
  ``v_P = L theta_dot + y'``, ``p_P = L theta + y`` with ``L`` the mast length (the tip's lever
  arm about G, ``phi_GP = L``) and ``y`` the misalignment. For a rigid spacecraft this channel
  equals the hub channel, so any excess measures the mast's flexible motion (optional:
  ``tip_template``).
* ``tip_disturbance`` (optional, off by default) -- paper eq. 4: a lateral force perturbation at
  the mast tip (``Fy_tip``, normalized like an acceleration perturbation of the tip), the tip's
  template ``W_zP`` mapped to G by ``phi_PG = 1 / L``.
* ``max_payload_mass`` -- the paper's ``W_Delta`` channel ``w_Delta (1 - delta)`` (eq. 5) with
  the mass normalized as the paper states it: ``delta = 0`` at the nominal 60 kg, ``delta = 1``
  at 70 kg (:mod:`lmi_codesign.models.elmo`); with ``w_Delta = 1`` it is 1 at 60 kg and 0 at
  70 kg, so it never exceeds 1 in the design range and no performance can hide behind it.
* ``rolloff`` -- controller roll-off ``|| W_C K S ||`` from hub-angle noise to the hub torque
  (paper's ``W_C``, against spill-over of neglected modes): the gain from angle noise to
  torque must fall below ``rolloff_gain`` (in units of ``J_G w^2``, the rigid-body stiffness
  of the template) above ``rolloff_hz``.
* ``piezo_rolloff`` (strategies III, IV) -- the same on the piezo loops, from charge noise on
  every ``gc_i`` to every voltage: below ``piezo_rolloff_gain / C_S`` above
  ``piezo_rolloff_hz``.
* ``voltage[i]`` (III, IV) -- **actuator limits, hard**: the voltage of patch ``i`` produced by
  the design disturbances must stay below ``voltage_limit`` V. The disturbances are the two
  that enter the design, at the level of the design torque ``T0 = disturbance_torque``: the
  template's hub acceleration perturbation ``a_dist_hub`` of size ``T0 / J_G`` (the rigid-body
  angular acceleration of that torque) and the thermal torque ``T_tip`` of size ``T0``, one
  channel each: ``voltage_hub[i]``: ``|| a_dist_hub -> v_i || (T0 / J_G) / voltage_limit <= 1``
  and ``voltage[i]``: ``|| T_tip -> v_i || T0 / voltage_limit <= 1``; ``torque_hub`` and
  ``torque`` (optional) likewise for the hub torque and ``torque_limit``. Without the first
  kind a controller could answer the template's perturbation with unlimited voltage.

gamma_perf (the paper's index, the tuning objective) is the max over the *soft* channels
(templates, roll-offs, mass term); ``gamma_performance`` is the same without the mass term.
The *hard* channels (voltage, torque) are constraints: a design is admissible only if each is
``<= 1``; in the search they enter the max multiplied by the current soft level, which
converges to "minimize gamma_perf subject to the limits" (:func:`StrategyConfig.problem`).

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
from ..models.channels import make_plant
from ..systems import System
from ..tolerances import TINY
from ..tunable import PD, PID, ControllerStructure, PlantParameterBlock, StaticGain
from ..tunable.multi import SharedPI
from .conventions import CHARGE_UNIT, MASS_CHANNEL, TORQUE_UNIT, Y_UNIT
from .reduce import modal_truncation
from .strategy_requirements import strategy_requirements
from .tolerances import POSITION_OUTPUT_RTOL

__all__ = ["STRATEGY_NAMES", "PAPER_TABLE2", "ElmoDesignOptions", "StrategyConfig",
           "strategy_config", "augmented_system", "TORQUE_UNIT", "Y_UNIT", "CHARGE_UNIT",
           "embed_theta", "is_hard", "VOLTAGE_LIMIT", "DISTURBANCE_TORQUE", "MASS_CHANNEL"]

STRATEGY_NAMES = ("I", "II", "III", "IV")

#: The paper's Table 2 (gamma_perf, max Mt in kg).
PAPER_TABLE2 = {"I": (1.3797, 60.82), "II": (2.4231, 60.0), "III": (1.0088, 63.94),
                "IV": (1.1726, 69.34)}



#: Default voltage limit of a piezo patch [V]: the paper's patches are 2 mm thick PZT. Soft PZT
#: has a coercive field of about 1 kV/mm and starts to depole under reverse fields of a few
#: hundred V/mm; a bipolar drive of +-0.2 kV/mm (+-400 V on 2 mm) keeps a safety factor of
#: 1.5-2.5 on depolarization (e.g. the manufacturers' ratings of -100/+400 V for patches of
#: 0.5 mm, scaled to 2 mm and made symmetric).
VOLTAGE_LIMIT = 400.0
#: Default thermal torque at the mast tip [N m] (the paper's scenario gives no magnitude).
DISTURBANCE_TORQUE = 0.5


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
        Include the template transported to the tip (paper eq. 3) [True].
    tip_disturbance : bool
        Include the paper's eq. 4 channel (disturbance entering at the mast tip, weighted at
        the hub) [False].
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
    piezo_rolloff : bool
        Roll-off channel on the piezo loops (III, IV) [True].
    piezo_rolloff_hz : float
        Its corner frequency [20 Hz, above the modes the patches damp].
    piezo_rolloff_gain : float
        High-frequency limit of the charge-noise-to-voltage gain in units of ``1 / C_S``
        (the patch's blocked capacitance) [1].
    voltage_limit : float or None
        Hard limit of every patch voltage [V] for the design disturbance [400 V, see
        :data:`VOLTAGE_LIMIT`]; None: no voltage channel.
    torque_limit : float or None
        Hard limit of the hub torque [N m] for the design disturbance [None: no channel].
    disturbance_torque : float
        Magnitude of the design disturbance of the limits, a torque at the mast tip [N m]
        [0.5, :data:`DISTURBANCE_TORQUE`].
    piezo_integral : bool or None
        Strategy IV's ``PI(y)`` on the patch voltages keeps its integral part [None: only
        without a voltage limit]. With integral action on ``y`` the closed loop has ``y = 0`` at
        DC, so the patches alone cancel the quasi-static bending of the design torque, which
        takes ``|y_static| / sum_i |a_i|`` volts on some patch (``a_i`` the static tip authority
        of patch ``i``): about 2 kV for 0.5 N m on the calibrated model, far above any PZT
        rating (:func:`lmi_codesign.elmo.floors.integral_voltage_floor` proves the value).
        Under a voltage limit IV therefore uses the proportional part ``P(y)`` only.
    robust_masses : tuple of float
        Tune one controller for several payload masses at once [()]: every channel is copied
        with the mass closed at each of these values (:mod:`.multimass`; requires
        ``tune_mass=False``); the channel names get ``"@<m>kg"``.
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
    tip_disturbance: bool = False
    mass_weight: float = 1.0
    tune_mass: bool = True
    payload_mass: float = 60.0
    rolloff: bool = True
    rolloff_hz: float = 2.0
    rolloff_gain: float = 10.0
    piezo_rolloff: bool = True
    piezo_rolloff_hz: float = 20.0
    piezo_rolloff_gain: float = 1.0
    voltage_limit: float | None = VOLTAGE_LIMIT
    torque_limit: float | None = None
    disturbance_torque: float = DISTURBANCE_TORQUE
    piezo_integral: bool | None = None
    robust_masses: tuple = ()
    pid_tau: float = 0.2
    pd_tau: float = 0.05
    min_integral: float = 0.01

    def __post_init__(self) -> None:
        for name in ("bandwidth_hz", "xi", "mass_weight", "rolloff_hz", "rolloff_gain",
                     "pid_tau", "pd_tau", "payload_mass", "min_integral", "piezo_rolloff_hz",
                     "piezo_rolloff_gain", "disturbance_torque"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise StructureError(f"ELMO design options: {name} must be positive and finite,"
                                     f" found {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("voltage_limit", "torque_limit"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise StructureError(f"ELMO design options: {name} must be None or positive "
                                     f"and finite, found {v!r}")
            object.__setattr__(self, name, float(v))
        masses = tuple(float(m) for m in self.robust_masses)
        if masses and (self.tune_mass or any(not (math.isfinite(m) and m > 0) for m in masses)
                       or len(set(masses)) != len(masses)):
            raise StructureError(f"ELMO design options: robust_masses must be distinct positive "
                                 f"masses with tune_mass=False, found {self.robust_masses!r} "
                                 f"(tune_mass={self.tune_mass})")
        object.__setattr__(self, "robust_masses", masses)
        if self.piezo_integral is not None and not isinstance(self.piezo_integral, bool):
            raise StructureError(f"ELMO design options: piezo_integral must be None, True or "
                                 f"False, found {self.piezo_integral!r}")
        for name in ("tip_template", "tip_disturbance", "tune_mass", "rolloff",
                     "piezo_rolloff"):
            if not isinstance(getattr(self, name), bool):
                raise StructureError(f"ELMO design options: {name} must be True or False, "
                                     f"found {getattr(self, name)!r}")

    @property
    def omega(self) -> float:
        return 2.0 * np.pi * self.bandwidth_hz

    @property
    def integral_on_y(self) -> bool:
        """Whether strategy IV's ``PI(y)`` keeps its integral part (see ``piezo_integral``)."""
        return self.voltage_limit is None if self.piezo_integral is None else self.piezo_integral


#: Requirement names whose channels are hard limits (constraints), not part of gamma_perf.
HARD_PREFIXES = ("voltage", "torque")


def is_hard(channel: str) -> bool:
    """True for the actuator-limit channels (constraints ``<= 1``, not part of gamma_perf)."""
    return channel.startswith(HARD_PREFIXES)


def _derivatives(sys: System, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(C_v, D_v, C_a, D_a)`` of the first and second derivative of output ``name``.

    Requires the output to have no feedthrough and ``C B = 0`` (a position output of a
    mechanical model): then ``y' = C A x`` and ``y'' = C A^2 x + C A B u`` exactly.
    """
    i = sys.output_index([name])[0]
    c, d = sys.C[i], sys.D[i]
    cb = c @ sys.B
    scale = max(np.abs(c).max() * np.abs(sys.B).max(), TINY)
    if np.abs(d).max() > 0 or np.abs(cb).max() > POSITION_OUTPUT_RTOL * scale:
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
    if strategy == "IV" and options.integral_on_y:
        # v_i = PI_i(s) y for every segment: one shared integrator (N separate PI blocks on the
        # same y would leave N - 1 uncontrollable integrator modes at s = 0, see SharedPI)
        blocks.append(SharedPI("pi_y", ("y_tip",), tuple(f"v{k + 1}" for k in range(n)),
                               scale=1.0))
    elif strategy == "IV":
        # the proportional part of PI(y) only: with integral action the patches must cancel
        # the static misalignment, which needs kilovolts (see ElmoDesignOptions.piezo_integral)
        blocks.append(StaticGain("p_y", ("y_tip",), tuple(f"v{k + 1}" for k in range(n)),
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
    reduced_hz : float or None
        The flexible modes kept by the design plant (None: the full model).
    """

    strategy: str
    model: object
    options: ElmoDesignOptions
    plant: Plant
    structure: ControllerStructure
    requirements: tuple
    fixed_parameters: dict = field(default_factory=dict)
    reduced_hz: float | None = None

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Requirement (channel) names, in the order of :meth:`problem`'s channels."""
        return tuple(r.name for r in self.requirements)

    @property
    def hard_channels(self) -> tuple[str, ...]:
        return tuple(n for n in self.channel_names if is_hard(n))

    def problem(self, hard_scale: float = 1.0):
        """The :class:`~lmi_codesign.synthesis.problem.TuningProblem` of this configuration.

        ``hard_scale`` multiplies the hard (actuator-limit) channels, so that the objective is
        ``max(soft channels, hard_scale * hard channels)``. With ``hard_scale`` equal to the
        current soft level ``g``, a point that meets the limits has objective ``g``, and every
        descent step from it keeps the limits met while it lowers the soft level: updating the
        scale between local runs (:mod:`.search`) minimizes gamma_perf subject to the limits.
        The certified channels always use ``hard_scale = 1``.
        """
        from ..synthesis.problem import TuningProblem

        g = float(hard_scale)
        if not (math.isfinite(g) and g > 0):
            raise StructureError(f"ELMO: hard_scale must be positive and finite, found {g!r}")
        reqs = tuple(replace(r, bound=r.bound / g) if is_hard(r.name) and g != 1.0 else r
                     for r in self.requirements)
        return TuningProblem(self.plant, self.structure, reqs,
                             fixed_parameters=self.fixed_parameters or None,
                             name=f"elmo-{self.strategy}")

    def with_mass(self, mass: float) -> "StrategyConfig":
        """The same strategy with the payload mass fixed at ``mass`` kg (not tuned)."""
        return strategy_config(self.strategy, self.model,
                               replace(self.options, tune_mass=False, payload_mass=float(mass)),
                               reduced_hz=self.reduced_hz)

    def reduced(self, hz: float | None) -> "StrategyConfig":
        """The same configuration on a search model keeping the modes up to ``hz`` Hz."""
        return strategy_config(self.strategy, self.model, self.options, reduced_hz=hz)

    def full(self) -> "StrategyConfig":
        """The same configuration on the full model (for evaluation and certification)."""
        return strategy_config(self.strategy, self.model, self.options)

    def mass_of(self, theta: Sequence[float]) -> float:
        """Payload mass [kg] of a parameter vector (the fixed mass when not tuned)."""
        if not self.options.tune_mass:
            return float(self.options.payload_mass)
        i = self.structure.parameter_names.index("payload_mass.delta")
        return float(self.model.parameter.to_value(float(theta[i])))

    def split(self, values: Sequence[float]) -> dict:
        """Channel values (in :attr:`channel_names` order) -> the reported indices.

        Returns ``{"channels": {name: value}, "gamma_perf": max over the soft channels (the
        paper's index, with the mass term), "gamma_performance": the same without the mass term,
        "hard": max over the hard channels (0 without any), "admissible": hard <= 1}``.
        """
        vals = dict(zip(self.channel_names, (float(v) for v in values)))
        soft = [v for n, v in vals.items() if not is_hard(n)]
        perf = [v for n, v in vals.items() if not is_hard(n) and n != MASS_CHANNEL]
        hard = [v for n, v in vals.items() if is_hard(n)]
        h = max(hard, default=0.0)
        return {"channels": vals, "gamma_perf": max(soft, default=0.0),
                "gamma_performance": max(perf, default=0.0), "hard": h,
                "admissible": h <= 1.0}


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
    plant = _design_plant(strategy, model, opts, reduced_hz)
    # the inertia at the *nominal* mass scales the start gains and the weights, so that the
    # requirements are the same physical bounds at every payload mass (Pareto points, mass
    # copies and robust certificates compare like with like)
    J = float(model.rigid_mass_matrix(model.config.nominal_mass)[2, 2])
    structure, fixed = _structure(strategy, model, opts, J)
    reqs = strategy_requirements(strategy, model, opts, plant, J,
                                 check_kinematics=reduced_hz is None)
    return StrategyConfig(strategy, model, opts, plant, structure, tuple(reqs), fixed,
                          reduced_hz)


def _design_plant(strategy: str, model, opts: ElmoDesignOptions,
                  reduced_hz: float | None) -> Plant:
    """The design plant of ``strategy`` (on the modal truncation at ``reduced_hz`` if given)."""
    n = model.segments
    piezo = strategy in ("III", "IV")
    sys = augmented_system(model, opts)
    if reduced_hz is not None:
        loop = (model.voltages, model.charges) if piezo else None
        sys = modal_truncation(sys, model.rigid_states, reduced_hz, peak_channel=loop)
    u, y = _strategy_signals(strategy, n)
    z = ["theta_ddot", "theta_dot", "tip_acc", "tip_vel", "tip_pos"]
    w = ["a_dist_hub", "T_tip"] + (["Fy_tip"] if opts.tip_disturbance else [])
    return make_plant(sys, w=w, u=u, z=z, y=y, parameters=(model.parameter,),
                      name=f"elmo-{strategy}", metadata={"strategy": strategy,
                                                         "variant": model.config.variant})


def _structure(strategy: str, model, opts: ElmoDesignOptions, J: float
               ) -> tuple[ControllerStructure, dict]:
    """The controller structure (plus the payload mass when tuned) and the fixed parameters."""
    lo, hi = model.config.mass_range
    blocks = _blocks(strategy, model.segments, opts, J, rigid_gains=True,
                     mast_length=float(model.config.mast_length))
    fixed = {}
    param = model.parameter
    if opts.tune_mass:
        d_lo, d_hi = param.to_delta(lo), param.to_delta(hi)
        d0 = float(np.clip(param.to_delta(opts.payload_mass), d_lo, d_hi))
        blocks.append(PlantParameterBlock(param, initial=d0, bounds=(d_lo, d_hi)))
    else:
        fixed = {"payload_mass": opts.payload_mass}
    return ControllerStructure(blocks), fixed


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
