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
  ``"calibrated"`` is the default of :class:`ElmoConfig`, :func:`build_elmo` and of every
  command (``lmi-codesign elmo``, ``lmi-codesign model elmo``): a design evaluated through the
  API sees the model it was tuned on.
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
from typing import Sequence

import numpy as np

from ..errors import ChannelError, ModelError
from ..plants import Plant, PlantParameter
from ..systems import System, connect
from .channels import make_plant
from .elmo_build import assemble, calibrate_ei_factor, elmo_fe_model, inverse_dynamics
from .elmo_config import (ATTACHMENT, DEFAULT_W, DEFAULT_Z, EPS33, EPS33_PAPER, HUB_INERTIA,
                          HUB_MASS, INPUTS, MASS_INPUTS, MASS_OUTPUTS, OUTPUTS, PAPER,
                          PAYLOAD_RANGE, SEGMENT_LENGTH, SEGMENT_MASS, STRATEGIES, ElmoConfig,
                          _charges, _volts, mast_section)

__all__ = ["ElmoConfig", "ElmoModel", "build_elmo", "elmo_system", "elmo_plant",
           "calibrate_ei_factor", "mast_section", "elmo_fe_model", "STRATEGIES", "INPUTS",
           "OUTPUTS", "PAPER"]

#: Re-exported data of :mod:`.elmo_config` (one import for the model and its data).
_DATA = (ATTACHMENT, EPS33, EPS33_PAPER, HUB_INERTIA, HUB_MASS, PAYLOAD_RANGE, SEGMENT_LENGTH,
         SEGMENT_MASS)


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
        return assemble(self.config, self.ei_factor, lfr=False,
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
        return inverse_dynamics(self.config, self.ei_factor, self._mass(payload_mass))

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
    system = assemble(config, factor, lfr=True, payload_mass=config.payload_mass, hub=config.hub)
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
