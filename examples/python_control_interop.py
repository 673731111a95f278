"""python-control in, python-control out: tune a PID on a plant built with ``control.interconnect``.

Run: ``python examples/python_control_interop.py [--quick]`` (a few seconds; ``--quick`` uses
fewer starts).

1. A two-inertia drive (motor and load coupled by a shaft) is written as a ``control.ss`` with
   named signals, an actuator lag as a ``control.tf``, a sensor-noise summing junction, and two
   performance weights. ``control.interconnect`` wires them by name into one system from
   ``(d, n, u)`` to ``(z_e, z_u, y)``.
2. :meth:`lmi_codesign.Plant.from_control` turns it into a plant: the signal names choose the
   channels (``w`` disturbances, ``u`` controls, ``z`` performance outputs, ``y``
   measurements).
3. A PID ``u = (kp + ki/s + kd s/(tau s + 1)) y`` is tuned by seeded multistart (nonsmooth
   method) and its closed loop certified: a proven interval ``[gamma_lo, gamma_hi]`` on
   ``||T_wz||_inf``.
4. The controller and the closed loop come back as ``control.StateSpace`` objects with their
   signal names (:meth:`lmi_codesign.System.to_control`); python-control then rebuilds the
   loop itself with ``interconnect`` and the two closed loops are compared.
"""

from __future__ import annotations

import argparse

import control
import numpy as np

from lmi_codesign import Plant, System
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, tune
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.tunable import PID, ControllerStructure

# two-inertia drive: motor J_m, load J_l, shaft stiffness k and damping c (SI units)
J_M, J_L, K_SHAFT, C_SHAFT = 1.0, 0.5, 20.0, 0.05


def drive_plant() -> control.StateSpace:
    """The generalized plant ``(d, n, u) -> (z_e, z_u, y)`` built with python-control."""
    A = [[0, 1, 0, 0],
         [-K_SHAFT / J_M, -C_SHAFT / J_M, K_SHAFT / J_M, C_SHAFT / J_M],
         [0, 0, 0, 1],
         [K_SHAFT / J_L, C_SHAFT / J_L, -K_SHAFT / J_L, -C_SHAFT / J_L]]
    B = [[0, 0], [1 / J_M, 0], [0, 0], [0, 1 / J_L]]        # motor torque, load disturbance
    C = [[1, 0, 0, 0], [0, 0, 1, 0]]                          # motor angle, load angle
    drive = control.ss(A, B, C, np.zeros((2, 2)), inputs=["tau", "d"],
                       outputs=["theta_m", "theta_l"],
                       states=["theta_m", "omega_m", "theta_l", "omega_l"], name="drive")
    actuator = control.tf([1.0], [0.02, 1.0], inputs="u", outputs="tau", name="actuator")
    sensor = control.summing_junction(inputs=["theta_m", "n"], output="y", name="sensor")
    # performance: load angle weighted at low frequency, control effort weighted at high
    w_e = control.tf([0.5, 2.0], [1.0, 0.02], inputs="theta_l", outputs="z_e", name="W_e")
    w_u = control.tf([0.1, 0.1], [0.01, 1.0], inputs="u", outputs="z_u", name="W_u")
    noise = control.tf([0.01], [1.0], inputs="n_raw", outputs="n", name="W_n")
    return control.interconnect([drive, actuator, sensor, w_e, w_u, noise],
                                inputs=["d", "n_raw", "u"], outputs=["z_e", "z_u", "y"],
                                name="drive_plant")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer starts")
    args = ap.parse_args()

    P = drive_plant()
    plant = Plant.from_control(P, w=["d", "n_raw"], u=["u"], z=["z_e", "z_u"], y=["y"])
    print(f"plant {plant.name!r}: {plant.n_states} states, w = {list(plant.w)}, "
          f"u = {list(plant.u)}, z = {list(plant.z)}, y = {list(plant.y)}")

    # negative feedback is in the gains' signs: u = PID(s) y with kp, kd < 0 stabilizes
    pid = PID("C", inputs="y", outputs="u", tau=0.05,
              initial_values={"kp": -1.0, "ki": -0.1, "kd": -1.0})
    problem = TuningProblem(plant, ControllerStructure([pid]))
    options = TuneOptions(starts=2 if args.quick else 4, seed=3, time_limit=20.0)
    result = tune(problem, options, progress=lambda line: print("  " + line))
    print(result.summary())
    print("tuned values:", {k: round(v, 6) for k, v in result.values.items()})

    # back to python-control, names kept
    K = result.controller.to_control()
    cl = plant.closed_loop(result.controller).to_control()
    print(f"controller: {type(K).__name__} {K.input_labels} -> {K.output_labels}, "
          f"{K.nstates} states")
    print(f"closed loop: {cl.input_labels} -> {cl.output_labels}, {cl.nstates} states")

    # python-control closes the same loop by names; the two closed loops must agree
    cl_pc = control.interconnect([P, K], inputs=["d", "n_raw"], outputs=["z_e", "z_u"])
    omega = np.logspace(-2, 3, 400)
    ours = System.from_control(cl).freqresp(omega)
    theirs = System.from_control(cl_pc).freqresp(omega)
    mismatch = float(np.max(np.abs(ours - theirs)) / np.max(np.abs(ours)))
    print(f"python-control interconnect vs lmi_codesign closed loop: relative difference "
          f"{mismatch:.2e} on {omega.size} frequencies")
    peak_grid = float(np.max(np.linalg.svd(ours, compute_uv=False)))
    print(f"largest singular value on the grid {peak_grid:.9g} <= certified gamma_hi "
          f"{result.gamma_hi:.9g}")
    assert mismatch < 1e-8, "the python-control and lmi_codesign closed loops differ"
    assert result.certified and peak_grid <= result.gamma_hi * (1 + 1e-12)


if __name__ == "__main__":
    main()
