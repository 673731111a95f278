"""Time simulation of the paper's scenario: a thermal torque at the mast tip.

The paper (Perez et al. 2016, Sec. 3.4) applies "a thermal torque induced by solar radiation"
at the mast tip and discusses the commands "even when the perturbation is not active", so the
perturbation switches on and off; it gives neither the profile nor the magnitude. We use a
documented profile (every value an option of :class:`ScenarioOptions`):

* a **thermal pulse**: the torque is 0 until ``t_on`` = 10 s, rises linearly to ``magnitude``
  in ``ramp`` = 10 s (the transient of entering the Earth's shadow, fast against the attitude
  loop, slow against the structure), holds for ``hold`` = 300 s (a quasi-static thermal
  moment), falls back to 0 in ``ramp`` seconds, and the response is followed until
  ``duration`` = 900 s. Default magnitude **0.5 N m**.

Outputs (physical units): payload misalignment ``y`` [mm] (tip displacement relative to the
hub line of sight) against the 17 mm budget; hub pointing error ``theta`` [deg] against
0.08 deg; hub torque [N m]; piezo voltages [V]. The closed loop is the *full* model with the
tuned controller and the co-designed payload mass. The system is linear, so every peak scales
with the magnitude: :meth:`SimulationResult.to_dict` also gives the peaks per N m and the torque
at which each budget is reached. The static misalignment (the plateau of the pulse) equals
``magnitude`` times the closed-loop DC gain ``T_tip -> y`` (:func:`static_misalignment`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..errors import StructureError
from ..systems import System, connect
from .strategies import TORQUE_UNIT, augmented_system

__all__ = ["ScenarioOptions", "SimulationResult", "tip_torque_loop", "simulate",
           "static_misalignment", "MISALIGNMENT_BUDGET_MM", "POINTING_BUDGET_DEG"]

MISALIGNMENT_BUDGET_MM = 17.0
POINTING_BUDGET_DEG = 0.08


@dataclass(frozen=True)
class ScenarioOptions:
    """The tip thermal-torque pulse (module docstring); times in s, magnitude in N m."""

    magnitude: float = 0.5
    t_on: float = 10.0
    ramp: float = 10.0
    hold: float = 300.0
    duration: float = 900.0
    dt: float = 0.05

    def __post_init__(self) -> None:
        for name in ("magnitude", "t_on", "ramp", "hold", "duration", "dt"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    np.isfinite(v) and (v >= 0 if name == "t_on" else v > 0)):
                kind = "non-negative" if name == "t_on" else "positive"
                raise StructureError(f"scenario: {name} must be {kind} "
                                     f"and finite, found {v!r}")
            object.__setattr__(self, name, float(v))
        if self.dt >= self.duration:
            raise StructureError(f"scenario: dt = {self.dt} must be below the duration "
                                 f"{self.duration}")
        if self.t_off + self.ramp > self.duration:
            raise StructureError(f"scenario: the pulse ends at {self.t_off + self.ramp:g} s, "
                                 f"after the simulated duration {self.duration:g} s")

    @property
    def t_off(self) -> float:
        """Start of the fall of the pulse [s]."""
        return self.t_on + self.ramp + self.hold

    def torque(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        up = np.clip((t - self.t_on) / self.ramp, 0.0, 1.0)
        down = np.clip((t - self.t_off) / self.ramp, 0.0, 1.0)
        return self.magnitude * (up - down)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories (physical units) and spec checks of one design."""

    strategy: str
    t: np.ndarray
    torque_tip: np.ndarray
    misalignment_mm: np.ndarray
    pointing_deg: np.ndarray
    hub_torque: np.ndarray
    voltages: np.ndarray
    static_misalignment_mm: float

    @property
    def max_misalignment_mm(self) -> float:
        return float(np.max(np.abs(self.misalignment_mm)))

    @property
    def max_pointing_deg(self) -> float:
        return float(np.max(np.abs(self.pointing_deg)))

    @property
    def misalignment_ok(self) -> bool:
        return self.max_misalignment_mm <= MISALIGNMENT_BUDGET_MM

    @property
    def pointing_ok(self) -> bool:
        return self.max_pointing_deg <= POINTING_BUDGET_DEG

    @property
    def magnitude(self) -> float:
        return float(np.max(np.abs(self.torque_tip)))

    @property
    def max_hub_torque(self) -> float:
        return float(np.max(np.abs(self.hub_torque)))

    @property
    def max_voltage(self) -> float:
        return float(np.max(np.abs(self.voltages))) if self.voltages.size else 0.0

    def to_dict(self) -> dict:
        """Peaks at the simulated magnitude, per N m, and the torque reaching each budget."""
        m = self.magnitude
        mis, pnt = self.max_misalignment_mm / m, self.max_pointing_deg / m
        return {"magnitude_Nm": m,
                "max_misalignment_mm": self.max_misalignment_mm,
                "static_misalignment_mm": self.static_misalignment_mm,
                "max_pointing_deg": self.max_pointing_deg,
                "max_hub_torque_Nm": self.max_hub_torque,
                "max_voltage_V": self.max_voltage,
                "misalignment_mm_per_Nm": mis, "pointing_deg_per_Nm": pnt,
                "voltage_V_per_Nm": self.max_voltage / m,
                "torque_at_misalignment_budget_Nm": (MISALIGNMENT_BUDGET_MM / mis if mis > 0
                                                     else None),
                "torque_at_pointing_budget_Nm": POINTING_BUDGET_DEG / pnt if pnt > 0 else None,
                "misalignment_ok": self.misalignment_ok, "pointing_ok": self.pointing_ok}


def tip_torque_loop(design) -> System:
    """Closed loop ``T_tip -> [y (mm), theta (deg), T_hub (N m), v_1..v_N (V)]`` (full model)."""
    cfg = design.config
    model = cfg.model
    sys = augmented_system(model, cfg.options)
    sys = connect(sys, model.parameter.block(model.parameter.to_delta(design.payload_mass)))
    u = [n for n in cfg.structure.outputs if n in sys.inputs]
    # echo the controls as outputs so that they survive the loop closure
    echo = System(np.zeros((0, 0)), np.zeros((0, len(u))), np.zeros((len(u), 0)),
                  np.eye(len(u)), u, [f"cmd_{n}" for n in u])
    B = np.array(sys.B)
    C = np.vstack([sys.C, np.zeros((len(u), sys.n_states))])
    D = np.vstack([sys.D, np.zeros((len(u), sys.n_inputs))])
    for i, n in enumerate(u):
        D[sys.n_outputs + i, sys.inputs.index(n)] = 1.0
    sys = System(sys.A, B, C, D, sys.inputs, list(sys.outputs) + list(echo.outputs), sys.states,
                 sys.name)
    K = cfg.structure.control_part(design.theta, name="K")
    outs = ["y_tip", "theta"] + [f"cmd_{n}" for n in u]
    cl = connect(sys, K, keep_outputs=outs)
    scale = np.array([1.0, 180.0 / np.pi] + [TORQUE_UNIT if n == "T_hub" else 1.0 for n in u])
    j = cl.input_index(["T_tip"])
    return System(cl.A, cl.B[:, j], scale[:, None] * cl.C, scale[:, None] * cl.D[:, j],
                  ["T_tip"], ["y_mm", "theta_deg"] + [f"{n}" for n in u], cl.states,
                  f"elmo-{design.strategy}-tip")


def static_misalignment(design, magnitude: float) -> float:
    """Final misalignment [mm] under a constant tip torque ``magnitude``: ``-C A^{-1} B + D``."""
    cl = tip_torque_loop(design)
    g = cl.D[0, 0] - cl.C[0] @ np.linalg.solve(cl.A, cl.B[:, 0])
    return float(g * magnitude)


def simulate(design, scenario: ScenarioOptions | None = None) -> SimulationResult:
    """Simulate the scenario (exact discretization with a first-order hold on the torque)."""
    sc = scenario or ScenarioOptions()
    cl = tip_torque_loop(design)
    if not cl.is_stable():
        raise StructureError(f"ELMO simulation: the closed loop of strategy {design.strategy} is "
                             "unstable on the full model")
    n = cl.n_states
    t = np.arange(0.0, sc.duration + 0.5 * sc.dt, sc.dt)
    u = sc.torque(t)
    # first-order hold: augment with (u, du/dt) held piecewise linear
    M = np.zeros((n + 2, n + 2))
    M[:n, :n] = cl.A
    M[:n, n] = cl.B[:, 0]
    M[n, n + 1] = 1.0
    E = expm(M * sc.dt)
    Phi, G0, G1 = E[:n, :n], E[:n, n], E[:n, n + 1]
    x = np.zeros(n)
    X = np.zeros((t.size, n))
    for k in range(t.size - 1):
        X[k] = x
        slope = (u[k + 1] - u[k]) / sc.dt
        x = Phi @ x + G0 * u[k] + G1 * slope
    X[-1] = x
    Y = X @ cl.C.T + np.outer(u, cl.D[:, 0])
    nv = cl.n_outputs - 3
    volts = Y[:, 3:] if nv > 0 else np.zeros((t.size, 0))
    return SimulationResult(design.strategy, t, u, Y[:, 0], Y[:, 1], Y[:, 2], volts,
                            static_misalignment(design, sc.magnitude))
