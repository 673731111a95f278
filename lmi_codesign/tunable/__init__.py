"""Tunable controller blocks and their stacking into a structured controller.

* :mod:`.base` -- the block protocol (:class:`TunableBlock`) and :class:`ParameterSpec`;
* :mod:`.blocks` -- :class:`StaticGain` (with a structure mask), :class:`PI`, :class:`PD`,
  :class:`PID` (derivative filter, time constant fixed or tunable), :class:`StateSpaceBlock`
  (fixed order) and :class:`PlantParameterBlock` (a normalized plant parameter ``delta``);
* :mod:`.multi` -- :class:`SharedPI` (several PI laws on one signal with one integrator);
* :mod:`.structure` -- :class:`ControllerStructure`, the augmented controller
  ``diag(C(s), delta I)`` with parameters addressed as ``"<block>.<param>"``.
"""

from .base import AffineBlock, ParameterSpec, TunableBlock
from .blocks import PD, PI, PID, PlantParameterBlock, StateSpaceBlock, StaticGain
from .multi import SharedPI
from .structure import Assembly, ControllerStructure

__all__ = ["ParameterSpec", "TunableBlock", "AffineBlock", "StaticGain", "PI", "PD", "PID",
           "StateSpaceBlock", "PlantParameterBlock", "SharedPI", "ControllerStructure", "Assembly"]
