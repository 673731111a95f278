"""Physical models: planar FE beams, TITOP substructures, rigid blocks, assembly, ELMO.

Modules, in the order a model is built:

* :mod:`.fe` -- bar + Euler-Bernoulli beam finite elements (consistent mass) and a monolithic
  FE frame model (the independent reference);
* :mod:`.piezo` -- laminar piezoelectric patch data;
* :mod:`.titop` -- TITOP models of beam segments, plain or piezo-actuated;
* :mod:`.rigid` -- kinematic transport, hub (direct dynamics), payload (inverse dynamics, mass
  as an LFR parameter), attitude integrator;
* :mod:`.ports`, :mod:`.assembly` -- ports and the assembly of blocks (chains and trees);
* :mod:`.channels` -- plants from a model's named signals;
* :mod:`.elmo`, :mod:`.elmo_summary` -- the ELMO spacecraft of Perez et al. (2016).
"""

from .assembly import Assembly, build_chain
from .channels import make_plant
from .elmo import (STRATEGIES, ElmoConfig, ElmoModel, build_elmo, calibrate_ei_factor,
                   elmo_plant, elmo_system)
from .elmo_summary import ElmoSummary, summarize
from .fe import BeamMesh, BeamSection, FrameModel, element_matrices
from .piezo import PiezoPatch
from .ports import Port, Substructure
from .rigid import (Payload, RigidHub, attitude_integrator, frame_rotation, hub_block,
                    kinematic_transport, payload_block)
from .titop import BeamSegment, ClampedModes, TitopOptions, clamped_modes, titop_segment

__all__ = [
    "BeamSection", "BeamMesh", "FrameModel", "element_matrices",
    "PiezoPatch", "BeamSegment", "TitopOptions", "ClampedModes", "clamped_modes",
    "titop_segment", "RigidHub", "hub_block", "Payload", "payload_block", "attitude_integrator",
    "kinematic_transport", "frame_rotation", "Port", "Substructure", "Assembly", "build_chain",
    "make_plant", "ElmoConfig", "ElmoModel", "ElmoSummary", "summarize", "build_elmo",
    "elmo_system",
    "elmo_plant", "calibrate_ei_factor", "STRATEGIES",
]
