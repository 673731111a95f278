"""Conventions shared by the ELMO strategy modules: design-plant units and a channel name.

The design plant measures torques in 1e4 N m, tip displacements in mm and patch charges in nC,
so that every tuned gain is of order one (:mod:`lmi_codesign.elmo.strategies`, which
re-exports these names).
"""

from __future__ import annotations

__all__ = ["TORQUE_UNIT", "Y_UNIT", "CHARGE_UNIT", "MASS_CHANNEL"]

TORQUE_UNIT = 1.0e4   # N m per design-plant unit of T_hub
Y_UNIT = 1.0e-3       # m per design-plant unit of y_tip (mm)
CHARGE_UNIT = 1.0e-9  # C per design-plant unit of gc_i (nC)

#: The mass-maximization channel (in gamma_perf, not in gamma_performance).
MASS_CHANNEL = "max_payload_mass"
