"""Certified bounds in your own test suite.

Keep "this design stays below gamma" as a test in your CI::

    from lmi_codesign.testing import assert_certified

    def test_pitch_loop_below_spec(plant, controller):
        assert_certified(plant, controller, gamma_max=1.2)

:func:`assert_certified` fails (``AssertionError``) with the proven interval in its message when
the closed loop is not certified stable with ``gamma_hi <= gamma_max``. The pytest plugin
(registered automatically when lmi_codesign is installed) adds:

* the fixture ``compleib``: a loader ``compleib(name) -> Plant`` for the shipped COMPleib
  problems;
* the marker ``@pytest.mark.compleib("AC15", "HE1", ...)``, which parametrizes a test over the
  named problems through the argument ``compleib_plant``.
"""

from __future__ import annotations

from typing import Any

from .errors import ArgumentTypeError
from .plants import Plant
from .systems import System

__all__ = ["assert_certified", "certified_interval"]


def certified_interval(plant: Plant | System, controller: System | None = None, **opts: Any):
    """Certify a closed loop and return the certification result.

    Parameters
    ----------
    plant : Plant or System
        A plant (then ``controller`` is required) or an already closed loop.
    controller : System, optional
        The controller, closed around ``plant`` by signal names.
    **opts
        Passed to :func:`lmi_codesign.certify.certify_system`.
    """
    from .certify import certify_system

    if isinstance(plant, Plant):
        if controller is None:
            raise ArgumentTypeError("certified_interval: a Plant needs a controller")
        cl = plant.closed_loop(controller)
    else:
        if controller is not None:
            raise ArgumentTypeError("certified_interval: give a controller only with a Plant")
        cl = plant
    return certify_system(cl, **opts)


def assert_certified(plant: Plant | System, controller: System | None = None, *,
                     gamma_max: float, **opts: Any):
    """Assert that the closed loop is proven stable with ``||T_wz||_inf <= gamma_max``.

    Returns the certification result so that a test can inspect it further. The failure
    message gives the interval actually proven (or why nothing was proven).
    """
    bound = certified_interval(plant, controller, **opts)
    if not bound.certified or bound.gamma_hi is None:
        raise AssertionError(
            f"closed loop not certified (stable={bound.stable}); proven lower bound "
            f"gamma_lo={bound.gamma_lo}; required gamma <= {gamma_max}")
    if bound.gamma_hi > gamma_max:
        raise AssertionError(
            f"certified interval [{bound.gamma_lo:.9g}, {bound.gamma_hi:.9g}] does not prove "
            f"gamma <= {gamma_max}" + (" (the lower bound proves it is violated)"
                                       if bound.gamma_lo is not None
                                       and bound.gamma_lo > gamma_max else ""))
    return bound
