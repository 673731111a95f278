"""The built-in example for ``lmi-codesign certify --example``: COMPleib AC15 with a shipped
static output-feedback controller (``lmi_codesign/data/ac15_example_controller.json``, computed
by ``examples/ac15_example_controller.py``; its provenance is stored in the file)."""

from __future__ import annotations

import json
from importlib import resources

from .. import compleib
from ..io import controller_from_dict
from ..plants import Plant
from ..systems import System

__all__ = ["example_ac15", "EXAMPLE_CONTROLLER"]

#: Resource name of the shipped example controller.
EXAMPLE_CONTROLLER = "ac15_example_controller.json"


def example_ac15() -> tuple[Plant, System]:
    """``(plant, controller)``: COMPleib AC15 and the shipped stabilizing controller."""
    plant = compleib.load("AC15")
    text = resources.files("lmi_codesign.data").joinpath(EXAMPLE_CONTROLLER).read_text()
    fields = json.loads(text)
    return plant, controller_from_dict(fields, plant, name=fields.get("name", "K"),
                                       where=f"lmi_codesign/data/{EXAMPLE_CONTROLLER}")
