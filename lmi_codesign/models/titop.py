"""TITOP (two-input two-output port) models of planar beam segments, plain or piezo-actuated.

A segment B is clamped-at-P / free-at-Q: it receives the acceleration ``a_P`` of its parent A
and the wrench ``W_{C/B,Q}`` its child C applies at Q, and returns the acceleration ``a_Q`` and
the wrench ``W_{B/A,P}`` it applies on A (:doc:`/titop`; D. Alazard, J. A. Perez, C.
Cumer, T. Loquen, "Two-input two-output port model for mechanical systems", AIAA SciTech 2015,
doi:10.2514/6.2015-1778; the state-space matrices follow Alazard's public
``TwoPort_NElementsBeamTyRz.m``, written here with the axial direction as well).

Construction (component mode synthesis, W. C. Hurty, AIAA J. 3(4), 1965; R. R. Craig, M. C. C.
Bampton, AIAA J. 6(7), 1968):

1. FE model of the segment (:mod:`.fe`), DOFs ``u``; change of coordinates ``u = T [u_P; q]``
   with ``u_i = tau_iP u_P + q_i`` and ``q_P = 0`` so that ``T' K T = diag(0, K_qq)``.
2. Clamped-at-P modes ``K_qq V = M_qq V Omega^2``, ``V' M_qq V = I``; participation factors
   ``L_P = V' M_qP``, modal displacements at Q ``Phi_Q = S_Q V``, residual mass
   ``D_P0 = M_PP - L_P' L_P``, piezo modal gains ``Phi_v = V' b_q``.
3. Optional truncation to the first ``n`` modes with *static augmentation*: the attachment
   vectors ``K_qq^{-1} S_Q'`` (and ``K_qq^{-1} b_q`` for the patches) are added and the small
   eigenproblem is re-solved on the enlarged basis (Ritz vectors used as modes). Q is a free
   interface, so without them the assembled frequencies are too high (:doc:`/titop`).

Equations, with modal damping ``Z = diag(xi)``:

.. math::

    \\ddot\\eta + 2 Z\\Omega\\dot\\eta + \\Omega^2\\eta = \\Phi_Q^T W_{C/B,Q} - L_P a_P + \\Phi_v v,

    a_Q = \\tau_{QP} a_P + \\Phi_Q\\ddot\\eta,\\quad
    W_{B/A,P} = -M_{PP} a_P - L_P^T\\ddot\\eta + \\tau_{QP}^T W_{C/B,Q},\\quad
    Q = \\Phi_v^T\\eta + C_S v .

State space (:doc:`/titop`, in scaled modal coordinates): the state is
``x = [Omega eta; eta']`` so that ``A = [[0, Omega], [-Omega, -2 Z Omega]]``; this is the same
system as the :doc:`/titop` page's ``x = [eta; eta']`` realization, with an A matrix whose norm is
``max(omega)`` instead of ``max(omega)^2`` (better conditioned when the modes span decades).

Note on the charge row: ``Q`` is a displacement-level output (charge follows strain), so its
feedthrough is ``[0, 0, C_S]``. :doc:`/titop` lists ``[Phi_v' Phi_Q', -Phi_v' L_P, C_S]``,
which would be the feedthrough of ``Phi_v' eta''`` (an acceleration-level quantity) and
contradicts its own ``Q = Phi_v' eta + C_S v``; the form used here is checked against the
monolithic FE charge in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..systems import System
from ..tolerances import BOUND_RTOL, TINY
from .fe import BeamMesh, BeamSection
from .piezo import PiezoPatch
from .ports import AXES, DOWNSTREAM, UPSTREAM, Port, Substructure, port_signals
from .tolerances import RIGID_RESIDUAL_RTOL, STATIC_MODE_RTOL

__all__ = ["BeamSegment", "TitopOptions", "ClampedModes", "clamped_modes", "titop_segment",
           "segment_transport"]


def segment_transport(length: float) -> np.ndarray:
    """``tau_QP`` of a segment along its local x axis: ``[[1,0,0],[0,1,L],[0,0,1]]``."""
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, float(length)], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class BeamSegment:
    """A uniform planar beam segment along its local x axis, from P (x = 0) to Q (x = L).

    Parameters
    ----------
    length : float
        ``L`` [m].
    EA, EI : float
        Axial [N] and bending [N m^2] stiffness.
    mass_per_length : float
        ``rho A`` [kg/m].
    patches : tuple of PiezoPatch
        Bonded piezo patches (each must lie inside ``[0, L]``); each adds one voltage input
        and one charge output.
    n_elements : int
        Number of equal FE elements (patch ends are added as extra nodes). Default 10.
    patch_stiffness : bool
        Add the patches' own stiffness (``PiezoPatch.section_increment``) to the elements they
        cover. Default False: the beam's data are taken as the segment's average properties
        with its patch (see :mod:`.elmo` for the ELMO discussion).
    patch_mass : bool
        Add the patches' own mass likewise. Default False.

    Raises
    ------
    ModelError
        On non-positive length, stiffness, mass or element count, or a patch outside
        ``[0, L]``.
    """

    length: float
    EA: float
    EI: float
    mass_per_length: float
    patches: tuple[PiezoPatch, ...] = ()
    n_elements: int = 10
    patch_stiffness: bool = False
    patch_mass: bool = False

    def __post_init__(self) -> None:
        for name in ("length", "EA", "EI", "mass_per_length"):
            try:
                v = float(getattr(self, name))
            except (TypeError, ValueError) as exc:
                raise ModelError(f"beam segment: {name} must be a positive number, found "
                                 f"{getattr(self, name)!r}") from exc
            if not np.isfinite(v) or v <= 0:
                raise ModelError(f"beam segment: {name} must be positive and finite, found {v}")
            object.__setattr__(self, name, v)
        if int(self.n_elements) != self.n_elements or self.n_elements < 1:
            raise ModelError(f"beam segment: n_elements must be a positive integer, found "
                             f"{self.n_elements!r}")
        object.__setattr__(self, "n_elements", int(self.n_elements))
        object.__setattr__(self, "patches", tuple(self.patches))
        L = self.length
        for k, p in enumerate(self.patches):
            if not isinstance(p, PiezoPatch):
                raise ModelError(f"beam segment: patch {k} must be a PiezoPatch, found "
                                 f"{type(p).__name__}")
            if p.start < 0 or p.end > L * (1 + BOUND_RTOL):
                raise ModelError(f"beam segment: patch {k + 1} spans [{p.start:g}, {p.end:g}] m, "
                                 f"outside its segment [0, {L:g}] m")

    @property
    def mass(self) -> float:
        """Beam mass without patches [kg]."""
        return self.mass_per_length * self.length

    @property
    def section(self) -> BeamSection:
        return BeamSection(self.EA, self.EI, self.mass_per_length)

    def mesh(self) -> BeamMesh:
        """The FE mesh, with every patch end a node and patch sections overlaid if asked."""
        breaks = [x for p in self.patches for x in (p.start, p.end)]
        overlays = []
        for p in self.patches:
            dEA, dEI, dm = p.section_increment()
            overlays.append((p.start, p.end, dEA if self.patch_stiffness else 0.0,
                             dEI if self.patch_stiffness else 0.0,
                             dm if self.patch_mass else 0.0))
        return BeamMesh.uniform(self.length, self.section, self.n_elements, breaks, overlays)

    def patch_vectors(self, mesh: BeamMesh) -> np.ndarray:
        """FE load/charge vectors ``b_v``, one column per patch: ``g_a (e_phi(x2) - e_phi(x1))``."""
        b = np.zeros((3 * mesh.n_nodes, len(self.patches)))
        for k, p in enumerate(self.patches):
            b[3 * mesh.node_at(p.start) + 2, k] -= p.actuation_gain
            b[3 * mesh.node_at(p.end) + 2, k] += p.actuation_gain
        return b


@dataclass(frozen=True)
class TitopOptions:
    """Options of the TITOP segment model.

    Parameters
    ----------
    modes : int or None
        Number of clamped-at-P modes kept; ``None`` keeps all FE modes (exact CMS).
    static_augmentation : bool
        When truncating, add the static attachment vectors at Q (3) and the static patch
        shapes (one per patch) to the basis and re-solve (:doc:`/titop`). Default True.
    damping : float
        Modal damping ratio of every clamped mode, ``0 <= xi < 1``. Not given by the paper;
        default 0.005 (a typical value for a deployable mast, as :doc:`/titop` suggests).
    """

    modes: int | None = None
    static_augmentation: bool = True
    damping: float = 0.005

    def __post_init__(self) -> None:
        if self.modes is not None and (int(self.modes) != self.modes or self.modes < 1):
            raise ModelError(f"TITOP options: modes must be a positive integer or None, found "
                             f"{self.modes!r}")
        if not (np.isfinite(self.damping) and 0.0 <= self.damping < 1.0):
            raise ModelError(f"TITOP options: damping ratio must be in [0, 1), found "
                             f"{self.damping}")


@dataclass(frozen=True, eq=False)
class ClampedModes:
    """Clamped-at-P modal data of a segment (:doc:`/titop`).

    Attributes
    ----------
    omega : (n,) array
        Clamped-mode angular frequencies [rad/s] (Ritz values when augmented).
    L_P : (n, 3) array
        Modal participation factors at P.
    Phi_Q : (3, n) array
        Modal displacements at Q.
    Phi_v : (n, n_patches) array
        Modal piezo gains ``V' b_q`` [N m/V] (also charge per modal coordinate).
    M_PP, D_P0 : (3, 3) arrays
        Rigid mass at P and residual mass ``M_PP - L_P' L_P``.
    tau_QP : (3, 3) array
        Kinematic transport from P to Q.
    C_S : (n_patches,) array
        Blocked capacitances [F].
    n_dynamic, n_static : int
        Kept clamped modes and static vectors added.
    n_fe_modes : int
        Number of clamped FE modes available (``3 * (nodes - 1)``).
    static_compliance_Q : (3, 3) array
        Exact FE flexibility at Q of the clamped segment, ``S_Q K_qq^-1 S_Q'`` (reference for
        the truncated models).
    """

    omega: np.ndarray
    L_P: np.ndarray
    Phi_Q: np.ndarray
    Phi_v: np.ndarray
    M_PP: np.ndarray
    D_P0: np.ndarray
    tau_QP: np.ndarray
    C_S: np.ndarray
    n_dynamic: int
    n_static: int
    n_fe_modes: int
    static_compliance_Q: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self) -> None:
        for f in ("omega", "L_P", "Phi_Q", "Phi_v", "M_PP", "D_P0", "tau_QP", "C_S",
                  "static_compliance_Q"):
            arr = np.array(getattr(self, f), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, f, arr)

    @property
    def n_modes(self) -> int:
        return self.omega.size


def _clamp_transform(mesh: BeamMesh) -> np.ndarray:
    n = mesh.n_nodes
    T = np.zeros((3 * n, 3 * n))
    T[:3, :3] = np.eye(3)
    for i in range(1, n):
        T[3 * i:3 * i + 3, :3] = segment_transport(mesh.nodes[i])
        T[3 * i:3 * i + 3, 3 * i:3 * i + 3] = np.eye(3)
    return T


@lru_cache(maxsize=64)
def _clamped_modes_cached(segment: BeamSegment, modes: int | None,
                          static_augmentation: bool) -> ClampedModes:
    mesh = segment.mesh()
    K, M = mesh.matrices()
    T = _clamp_transform(mesh)
    KT, MT = T.T @ K @ T, T.T @ M @ T
    rigid_k = np.max(np.abs(KT[:3, :])) / max(np.max(np.abs(K)), TINY)
    if rigid_k > RIGID_RESIDUAL_RTOL:  # pragma: no cover - guards the change of coordinates
        raise ModelError(f"TITOP segment: rigid part of T'KT is not zero ({rigid_k:.2e})")
    M_PP, M_qP, M_qq, K_qq = MT[:3, :3], MT[3:, :3], MT[3:, 3:], KT[3:, 3:]
    M_qq, K_qq = 0.5 * (M_qq + M_qq.T), 0.5 * (K_qq + K_qq.T)
    nq = K_qq.shape[0]
    S_Q = np.zeros((3, nq))
    S_Q[:, nq - 3:] = np.eye(3)
    bT = T.T @ segment.patch_vectors(mesh)
    b_q = bT[3:, :]
    lam, V = sla.eigh(K_qq, M_qq)
    n_dyn = nq if modes is None else min(int(modes), nq)
    n_static = 0
    if n_dyn < nq:
        Vn = V[:, :n_dyn]
        if static_augmentation:
            Psi = sla.solve(K_qq, np.hstack([S_Q.T, b_q]), assume_a="pos")
            Psi = Psi - Vn @ (Vn.T @ (M_qq @ Psi))
            G = Psi.T @ M_qq @ Psi
            s, U = np.linalg.eigh(0.5 * (G + G.T))
            keep = (s > STATIC_MODE_RTOL * max(float(np.max(s)), TINY) if s.size
                    else np.zeros(0, bool))
            Psi = Psi @ U[:, keep] / np.sqrt(s[keep])
            basis = np.hstack([Vn, Psi])
            Kr = basis.T @ K_qq @ basis
            Mr = basis.T @ M_qq @ basis
            lam, W = sla.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
            V = basis @ W
            n_static = int(np.count_nonzero(keep))
        else:
            lam, V = lam[:n_dyn], Vn
    if np.any(lam <= 0):
        raise ModelError(f"TITOP segment: non-positive clamped eigenvalue {lam.min():.3g}")
    L_P = V.T @ M_qP
    Phi_Q = S_Q @ V
    comp = S_Q @ sla.solve(K_qq, S_Q.T, assume_a="pos")
    return ClampedModes(np.sqrt(lam), L_P, Phi_Q, V.T @ b_q, M_PP, M_PP - L_P.T @ L_P,
                        segment_transport(segment.length),
                        np.array([p.blocked_capacitance for p in segment.patches]),
                        n_dyn, n_static, nq, comp)


def clamped_modes(segment: BeamSegment, options: TitopOptions = TitopOptions()) -> ClampedModes:
    """Clamped-at-P modal data of a segment (cached; identical segments share the work)."""
    return _clamped_modes_cached(segment, options.modes, bool(options.static_augmentation))


def titop_segment(segment: BeamSegment, options: TitopOptions = TitopOptions(),
                  name: str = "seg", *, modal_force: bool = False) -> Substructure:
    """The (actuated) TITOP model of a beam segment as a :class:`Substructure`.

    Signals (``k`` = 1..n_patches; components ``[x]``, ``[y]``, ``[t]`` in the segment frame):

    * inputs ``{name}.W_Q[.]`` (wrench of the child on the segment at Q), ``{name}.a_P[.]``
      (acceleration of P), ``{name}.v{k}`` (patch voltages [V]);
    * outputs ``{name}.a_Q[.]``, ``{name}.W_P[.]`` (wrench of the segment on its parent at P),
      ``{name}.Q{k}`` (patch charge [C], with the ``C_S v`` feedthrough), ``{name}.gc{k}``
      (bridged charge ``Q - C_S v = Phi_v' eta``: no feedthrough, for charge feedback without
      an algebraic loop), ``{name}.d_Q[.]`` (strain-only displacement of Q relative to the
      clamp frame at P, ``Phi_Q eta``).
    * with ``modal_force=True`` also inputs ``{name}.f{i}`` (a generalized force on modal
      coordinate ``i``, entering the modal equation beside ``Phi_Q' W_Q - L_P a_P``) and outputs
      ``{name}.rate{i}`` (the modal velocity ``eta_i'``): the ports through which an assembly
      closes a damping law on the *assembled* modes (:func:`lmi_codesign.models.damping.
      assembled_damping`). The force reaches ``a_Q`` and ``W_P`` through ``eta''`` like every
      other modal load, so the accelerations stay the derivatives of the velocities.

    States ``{name}.weta{i}`` (``omega_i eta_i``: modal displacement scaled by the mode's
    frequency, so that the realization stays well conditioned) and ``{name}.eta{i}_dot``
    (modal velocity). Ports: ``P`` (upstream), ``Q``
    (downstream, with the ``d_Q`` deflection outputs).

    Properties (:doc:`/titop`, checked in the tests): at DC the wrench at P is
    ``-M_PP a_P + tau_QP' W_Q`` whatever the truncation, so rigid masses of assemblies are
    exact; with all modes the static compliance at Q is exact, and with static augmentation it
    stays exact under truncation.
    """
    md = clamped_modes(segment, options)
    n, npz = md.n_modes, len(segment.patches)
    w = md.omega
    # state x = [Omega eta; eta'] (modal form scaled by the frequencies: A has eigenvalues of
    # the same magnitudes as Omega itself instead of Omega^2, which keeps DC gains and
    # frequency responses accurate when the modes span many decades)
    Om = np.diag(w)
    ZOm = np.diag(2.0 * options.damping * w)
    Z0 = np.zeros((n, n))
    A = np.block([[Z0, Om], [-Om, -ZOm]])
    nf = n if modal_force else 0
    Bacc = np.hstack([md.Phi_Q.T, -md.L_P, md.Phi_v, np.eye(n)[:, :nf]])   # rows of eta''
    nu = 6 + npz + nf
    B = np.vstack([np.zeros((n, nu)), Bacc])
    Cacc = np.hstack([-Om, -ZOm])                               # eta'' = Cacc x + Bacc u
    Ceta = np.hstack([np.diag(1.0 / w), Z0])                    # eta = Ceta x
    C = np.vstack([md.Phi_Q @ Cacc,
                   -md.L_P.T @ Cacc,
                   md.Phi_v.T @ Ceta,
                   md.Phi_v.T @ Ceta,
                   md.Phi_Q @ Ceta,
                   np.hstack([Z0, np.eye(n)])[:nf]])
    tau = md.tau_QP
    Dfeed = np.zeros((6, nu))
    Dfeed[:3, 3:6] = tau
    Dfeed[3:6, :3] = tau.T
    Dfeed[3:6, 3:6] = -md.M_PP
    D = np.vstack([Dfeed + np.vstack([md.Phi_Q, -md.L_P.T]) @ Bacc,
                   np.hstack([np.zeros((npz, 6)), np.diag(md.C_S), np.zeros((npz, nf))]),
                   np.zeros((npz, nu)),
                   np.zeros((3 + nf, nu))])
    WQ, aP = port_signals(name, "W", "Q"), port_signals(name, "a", "P")
    aQ, WP = port_signals(name, "a", "Q"), port_signals(name, "W", "P")
    dQ = port_signals(name, "d", "Q")
    v = [f"{name}.v{k + 1}" for k in range(npz)]
    inputs = list(WQ) + list(aP) + v + [f"{name}.f{i + 1}" for i in range(nf)]
    outputs = (list(aQ) + list(WP) + [f"{name}.Q{k + 1}" for k in range(npz)]
               + [f"{name}.gc{k + 1}" for k in range(npz)] + list(dQ)
               + [f"{name}.rate{i + 1}" for i in range(nf)])
    states = [f"{name}.weta{i + 1}" for i in range(n)] + [f"{name}.eta{i + 1}_dot"
                                                          for i in range(n)]
    system = System(A, B, C, D, inputs, outputs, states, name)
    ports = (Port("P", UPSTREAM, aP, WP, (0.0, 0.0)),
             Port("Q", DOWNSTREAM, aQ, WQ, (segment.length, 0.0), deflection=dQ))
    meta = {"length": segment.length, "modal": md, "options": options, "segment": segment,
            "voltages": tuple(v), "axes": AXES, "modal_force": bool(modal_force)}
    return Substructure(system, ports, kind="segment", metadata=meta)
