"""The full model (derive.biped.full_model) evaluated on many gait samples at once.

The gait generator needs, for arrays of body and foot poses: the legs' joint
angles (the full model's analytic IK, ``full_model.leg_ik_exprs``), link CoMs
and pitches, the whole-body CoG, the full side of the pseudo angular momentum
(Takenaka Appendix A (23)) and the simple-model constants of Sec. 2.1 -- all of
them the expressions of issue 7's one derivation path (params/biped_full.toml
-> derive/mechanics/planar.py -> derive/biped/full_model.py), lambdified there;
nothing here is a second kinematics.  What this module adds:

* ``GaitModel.pose`` / ``links``: those expressions on arrays (9, ...) of poses;
* ``GaitModel.centroidal_am``: the discrete angular momentum about the CoG
  between two samples (ours, for constraint 3; see its docstring);
* ``robot_constants``: the description's numbers the gait file carries in its
  header (``robot.*``) so that the independent reference
  (verify/reference/biped_running.py) can rebuild the robot without derive/.

Conventions: /work/coord/HELPERS.md "Biped conventions" (= full_model.py).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from ..params import ParamError
from . import full_model as fm

# Header keys robot.* of the gait file, in this order (read by runtime_c/biped/sim_biped_run.c and
# verify/reference/biped_running.py).
ROBOT_KEYS = ("m_body", "I_body", "cx_body", "c_body", "m_thigh", "I_thigh", "l_thigh", "c_thigh", "m_shank",
              "I_shank", "l_shank", "c_shank", "m_foot", "I_foot", "cx_foot", "cz_foot", "sole", "heel", "toe",
              "z_stand")

_NP = (np.arctan2, np.sqrt, np.maximum, np.minimum)


def robot_constants(desc) -> dict[str, float]:
    """The seven-link description's numbers as the gait header's robot.* keys (torso CoM (cx, c) in its
    frame; limbs with their CoM on the link axis c below the joint; foot CoM (cx, cz); sole, heel, toe of
    the foot's points).  ParamError if the description is not the seven-link biped the reference
    rebuilds (both legs equal, limb CoMs on the axis, sole below the ankle, upright reference)."""
    b = {x.name: x for x in desc.bodies}

    def need(cond, key, what):
        if not cond:
            raise ParamError(f"{desc.path}: key '{key}': not a seven-link biped the gait generator handles; "
                             f"allowed: {what}")
    for n in fm.LINKS:
        need(n in b, "body", "bodies " + ", ".join(fm.LINKS))
    for part in ("thigh", "shank", "foot"):
        b0, b1 = b[f"{part}_0"], b[f"{part}_1"]
        need((b0.mass, b0.com, b0.inertia, b0.length, b0.points) == (b1.mass, b1.com, b1.inertia, b1.length,
                                                                       b1.points), f"body.{part}_1", "both legs equal")
    for part in ("thigh", "shank"):
        need(b[f"{part}_0"].com[0] == 0.0 and b[f"{part}_0"].length, f"body.{part}_0.com",
             "limb CoMs on the link axis (x = 0) and a length")
    pts = b["foot_0"].points
    need({"sole", "heel", "toe"} <= set(pts) and pts["sole"][0] == 0.0, "body.foot_0.points",
         "sole (directly below the ankle), heel and toe points")
    ref = desc.reference
    knee = ref.get("knee_0", 0.0)
    need(abs(ref.get("hip_0", 0.0) + 0.5 * knee) < 1e-12 and abs(ref.get("ankle_0", 0.0) + 0.5 * knee) < 1e-12
         and b["thigh_0"].length == b["shank_0"].length, "reference",
         "an upright reference with the ankles under the hip (hip = ankle = -knee/2, equal limbs)")
    t, th, sh, f = b["torso"], b["thigh_0"], b["shank_0"], b["foot_0"]
    return dict(m_body=t.mass, I_body=t.inertia, cx_body=t.com[0], c_body=t.com[1],
                m_thigh=th.mass, I_thigh=th.inertia, l_thigh=th.length, c_thigh=-th.com[1],
                m_shank=sh.mass, I_shank=sh.inertia, l_shank=sh.length, c_shank=-sh.com[1],
                m_foot=f.mass, I_foot=f.inertia, cx_foot=f.com[0], cz_foot=f.com[1],
                sole=-pts["sole"][1], heel=pts["heel"][0], toe=pts["toe"][0], z_stand=float(ref.get("z_b", 0.0)))


@dataclass(frozen=True)
class Links:
    """Link CoMs x, z [m] and absolute pitches th [rad], each (7, ...) in full_model.LINKS order; the
    whole-body CoG xc, zc (...); the knee angles (2, ...) and cos_knee (2, ...) of the IK (|cos| > 1:
    out of reach, the leg then stretched towards the foot)."""
    x: np.ndarray
    z: np.ndarray
    th: np.ndarray
    xc: np.ndarray
    zc: np.ndarray
    q: np.ndarray
    cos_knee: np.ndarray

    @property
    def knees(self) -> np.ndarray:
        return self.q[[4, 7]]

    @property
    def reachable(self) -> bool:
        return bool(np.all(np.abs(self.cos_knee) <= 1.0))


class GaitModel:
    """Vectorized evaluation of the full model for the gait: every array argument broadcasts.

    Built from full_model.symbolic() (the symbolic full model, cached per description) by lambdify, and
    full_model.simple_constants() -- not from FullModel, whose dynamics (M, h) the gait does not need
    and which take seconds to build."""

    def __init__(self, path: str | Path = fm.DESCRIPTION):
        S = fm.symbolic(str(path))
        self.S = S
        pm = S.pm
        self.desc = pm.desc
        self.L1, self.L2 = S.L1, S.L2
        lam = lambda e: sp.lambdify([pm.q], e, modules="numpy", cse=True)     # noqa: E731
        self._coms = lam([list(c) for c in S.link_coms])
        self._pitch = lam(list(S.link_pitch))
        self._cog = lam(list(S.cog))
        self._pseudo = lam(S.pseudo_L)
        self.masses = np.array([self.desc.body(b).mass for b in fm.LINKS])
        self.inertias = np.array([self.desc.body(b).inertia for b in fm.LINKS])
        self.m_total = float(self.masses.sum())
        self.C_full = np.array(S.C_full)
        self.q_ref = np.array(self.desc.q_reference())
        self.constants = fm.simple_constants(S)
        self.robot = robot_constants(self.desc)

    def pose(self, body, foot0, foot1):
        """q (9, ...) from body (x_b, z_b, theta_b) and the two ankle poses (full_model.leg_ik_exprs),
        and cos_knee (2, ...)."""
        body = np.broadcast_arrays(*[np.asarray(v, float) for v in body], *[np.asarray(v, float) for v in foot0],
                                   *[np.asarray(v, float) for v in foot1])
        b, f0, f1 = body[:3], body[3:6], body[6:]
        out, cosk = list(b), []
        for f in (f0, f1):
            hip, knee, ankle, c = fm.leg_ik_exprs(b, f, self.L1, self.L2, _NP)
            out += [hip, knee, ankle]
            cosk.append(c)
        return np.array(out), np.array(cosk)

    def links(self, body, foot0, foot1) -> Links:
        q, cosk = self.pose(body, foot0, foot1)
        z0 = 0.0 * q[0]
        coms = np.array(self._coms(list(q))) + z0           # (7, 2, ...)
        th = np.array([t + z0 for t in self._pitch(list(q))])
        xc, zc = (np.asarray(c) + z0 for c in self._cog(list(q)))
        return Links(coms[:, 0], coms[:, 1], th, xc, zc, q, cosk)

    def pseudo_angular_momentum(self, q):
        """Takenaka (23), the full model's side (no C_st): full_model's expression on q (9, ...)."""
        return np.asarray(self._pseudo(list(q)), dtype=float) + 0.0 * q[0]

    def centroidal_am(self, a: Links, b: Links, dt: float):
        """Discrete angular momentum about the CoG between sample a (k) and sample b (k + 1) [kg m^2/s]:

            H(k+1/2) = sum_j m_j (rz_j(k) rx_j(k+1) - rx_j(k) rz_j(k+1)) / dt + I_j (th_j(k+1) - th_j(k)) / dt,

        r_j = (x_j - x_cog, z_j - z_cog) at the same sample.  Ours (not in the paper): the exact discrete
        counterpart of the moment by central second differences, sum_j m_j (z_j x_j'' - x_j z_j'') +
        I_j th_j'' = m_total (z_c x_c'' - x_c z_c'') + (H(k+1/2) - H(k-1/2)) / dt (the identity
        z_k (x_{k+1} - 2 x_k + x_{k-1}) - x_k (...) = (z_k x_{k+1} - x_k z_{k+1}) - (z_{k-1} x_k - x_{k-1} z_k)).
        So two motions with the same CoG and the same H (up to a constant) have the same ground-reaction
        moment about every floor point, sample by sample."""
        m, I = self.masses.reshape((7,) + (1,) * (a.x.ndim - 1)), self.inertias.reshape((7,) + (1,) * (a.x.ndim - 1))
        rxa, rza, rxb, rzb = a.x - a.xc, a.z - a.zc, b.x - b.xc, b.z - b.zc
        return ((m * (rza * rxb - rxa * rzb)).sum(0) + (I * (b.th - a.th)).sum(0)) / dt


def point_mass_am(m, xa, za, xb, zb, xca, zca, xcb, zcb, I_w, th_a, th_b, dt: float):
    """The same discrete angular momentum about the CoG for point masses m (n,) at (x, z) (n, ...) and a
    flywheel I_w of angle th: the simple model of Fig. 2 (pendulum, two foot masses, flywheel)."""
    m = np.asarray(m, float).reshape((-1,) + (1,) * (np.ndim(xa) - 1))
    rxa, rza, rxb, rzb = xa - xca, za - zca, xb - xcb, zb - zcb
    return ((m * (rza * rxb - rxa * rzb)).sum(0) + I_w * (th_b - th_a)) / dt


@lru_cache(maxsize=2)
def gait_model(path: str = str(fm.DESCRIPTION)) -> GaitModel:
    """The GaitModel of the description at ``path``, built once per process (~2 s of SymPy)."""
    return GaitModel(path)
