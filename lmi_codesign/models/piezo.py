"""Laminar piezoelectric patch (PEA) on a beam: constitutive data and its beam-level coupling.

Standard laminar-piezo theory (poling direction 3, strain direction 1, ``E_3 = v / t_p``;
IEEE Std 176-1987 notation), written for a patch bonded on a beam at the distance ``z_p`` from
the neutral axis (:doc:`/titop`; D. Alazard and co-workers' piezo TITOP, J. A. Perez et
al., IFAC-PapersOnLine 49(17), 2016, arXiv:1602.07591, derive the same quantities from an FE
model of the patch):

.. math::

    S_1 = T_1 / E_p + d_{31} E_3,\\qquad D_3 = d_{31} T_1 + \\varepsilon_{33}^T E_3 .

The patch acts on the beam as a uniform moment ``g_a v`` over its length, with
``g_a = E_p d31 b_p z_p`` [N m/V], i.e. a couple pair ``-g_a v`` at ``x1`` and ``+g_a v`` at
``x2``. The charge collected by its electrodes is
``Q = g_a (phi(x2) - phi(x1)) + C_S v``, with the blocked (clamped) capacitance
``C_S = (eps33^T - d31^2 E_p) b_p l_p / t_p = eps33^T (1 - k31^2) b_p l_p / t_p``.
The same vector drives the structure and reads the charge (reciprocity), so ``v -> Q`` is
collocated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

__all__ = ["PiezoPatch", "EPSILON_0"]

#: Vacuum permittivity [F/m].
EPSILON_0 = 8.8541878128e-12


@dataclass(frozen=True)
class PiezoPatch:
    """A piezoelectric patch bonded on a beam segment.

    Parameters
    ----------
    start : float
        Abscissa of the patch's first end along the segment, measured from P [m].
    length, width, thickness : float
        ``l_p, b_p, t_p`` [m]. Defaults: the ELMO table (80 mm, 30 mm, 2 mm).
    modulus : float
        ``E_p`` [Pa] (ELMO: 50 GPa).
    d31 : float
        Piezoelectric constant [m/V] (ELMO: -150e-12).
    eps33 : float
        Permittivity at constant stress ``eps33^T`` [F/m]. Default **1.59e-8 F/m**, not the
        paper's 1.59e-12 F/m: that value is below the vacuum permittivity and gives
        ``k31^2 = 708``, hence a negative blocked capacitance (:doc:`/elmo`);
        1.59e-8 F/m (``eps_r ~ 1800``, typical PZT) gives ``k31^2 = 0.071``.
    offset : float
        ``z_p``, signed distance from the beam's neutral axis to the patch mid-plane [m].
        Default 71.5 mm: the outer surface of the 141 mm ELMO tube plus half the patch
        thickness, ignoring the neutral-axis shift caused by the patch itself (:doc:`/titop`
        sec. 2: that shift would bring ``g_a`` from -1.61e-2 to about -0.96e-2 N m/V).
    density : float
        Patch density [kg/m^3] (ELMO: 7600), used only when the patch mass is modelled.

    Raises
    ------
    ModelError
        On non-positive geometry, modulus, permittivity or density, a non-finite ``d31`` or
        offset, or data giving a non-positive blocked capacitance (``k31^2 >= 1``).
    """

    start: float
    length: float = 0.08
    width: float = 0.03
    thickness: float = 0.002
    modulus: float = 50e9
    d31: float = -150e-12
    eps33: float = 1.59e-8
    offset: float = 0.0715
    density: float = 7600.0

    def __post_init__(self) -> None:
        for name in ("length", "width", "thickness", "modulus", "eps33", "density"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise ModelError(f"piezo patch at x = {self.start} m: {name} must be positive and "
                                 f"finite, found {v}")
            object.__setattr__(self, name, v)
        for name in ("start", "d31", "offset"):
            v = float(getattr(self, name))
            if not np.isfinite(v):
                raise ModelError(f"piezo patch: {name} must be finite, found {v}")
            object.__setattr__(self, name, v)
        if self.start < 0:
            raise ModelError(f"piezo patch: start must be >= 0 (measured from P), found "
                             f"{self.start} m")
        if self.k31_squared >= 1.0:
            raise ModelError(
                f"piezo patch: coupling k31^2 = d31^2 E_p / eps33 = {self.k31_squared:.4g} >= 1, "
                f"so the blocked capacitance would be non-positive (eps33 = {self.eps33:.3g} F/m; "
                f"vacuum permittivity is {EPSILON_0:.3g} F/m). The ELMO paper's 1.59e-12 F/m is "
                f"such a value; 1.59e-8 F/m is the physical one "
                f"(see the ELMO page of the documentation)")

    @property
    def end(self) -> float:
        """Abscissa of the patch's second end [m]."""
        return self.start + self.length

    @property
    def k31_squared(self) -> float:
        """Coupling factor ``k31^2 = d31^2 E_p / eps33^T``."""
        return self.d31**2 * self.modulus / self.eps33

    @property
    def actuation_gain(self) -> float:
        """``g_a = E_p d31 b_p z_p`` [N m/V] (moment per volt; also charge per radian)."""
        return self.modulus * self.d31 * self.width * self.offset

    @property
    def free_capacitance(self) -> float:
        """``C_T = eps33^T b_p l_p / t_p`` [F] (stress-free)."""
        return self.eps33 * self.width * self.length / self.thickness

    @property
    def blocked_capacitance(self) -> float:
        """``C_S = (eps33^T - d31^2 E_p) b_p l_p / t_p`` [F] (strain-free)."""
        return (self.eps33 - self.d31**2 * self.modulus) * self.width * self.length / self.thickness

    @property
    def mass(self) -> float:
        """Patch mass [kg]."""
        return self.density * self.width * self.thickness * self.length

    def section_increment(self) -> tuple[float, float, float]:
        """``(dEA, dEI, d(rho A))`` the patch adds to the beam section over its length.

        ``dEI = E_p b_p t_p (z_p^2 + t_p^2 / 12)`` (parallel-axis term about the beam's neutral
        axis, whose shift is ignored as for ``g_a``), ``dEA = E_p b_p t_p``,
        ``d(rho A) = rho_p b_p t_p``.
        """
        bt = self.width * self.thickness
        return (self.modulus * bt, self.modulus * bt * (self.offset**2 + self.thickness**2 / 12),
                self.density * bt)
