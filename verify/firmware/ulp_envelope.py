"""Rounding envelope of the double emulated-MCU stand-up against the host (H21, issue 11).

The target and the host run the same IEEE binary64 operations; they differ only where libm
does (newlib's sin/cos against glibc's, an ulp apart on some arguments): in the torque of
Kimura (21) (observed: 1 ulp, at 4..26 of the 1501..3001 control steps) and in the plant's
forward dynamics.  Until such a difference moves a sensor reading across a quantization
boundary (gyro LSB 1e-3 rad/s, encoder counts), the controller reads bit-identical sensors on
both, commands bit-identical torques (where libm agrees), and so does not act on the
difference at all: for it the loop is open, and the difference of the true psi grows at the
open-loop pole of the upright pendulum, lambda = 7.84 1/s (the unstable eigenvalue of A at
psi = 0, measured as the growth rate of every envelope below): x 2.5e10 over the experiment
case's 3 s.  The experiment case, order 5, M4F: 1.4e-17 rad at t = 1 s, 1.0e-10 at 3 s; with
(21) over beta^2 (same instructions, the torque again 1 ulp apart where it differs) 5.6e-17 at
0.5 s, 1.7e-8 at 3 s.  Which steps carry the ulps is luck of the arguments, so a fixed bound
such as the former 1e-8 is not a property of the code.

The envelope is measured on the host run itself: its plant is replayed from its recorded
torques (build/double/ulp_replay, which reproduces its psi bit for bit -- checked), then

  S_tau(t)  = |psi(every torque command 1 ulp high) - psi_host(t)|
  S_libm(t) = |psi(every sin and cos of the plant 1 ulp high) - psi_host(t)|

the coherent worst case of the two sources (every call off, all in the same direction; the
runs have a few per cent of them off).  Before the first differing sensor reading the double
target must stay within

  |psi_target - psi_host| <= K (S_tau + S_libm) + ulp(psi_host),   K = 2

K = 2: each source may be 2 ulp off at every call, all in the same direction (a sin/cos ulp can
move (21)'s torque by more than an ulp of it).  Observed, both forms of (21) (as is, and over
beta^2), every case and order, M4F and M0+: at most 3 % of the tolerance.  Twice the tolerance
is reported, and so is a torque off by a fixed 1e-15 N m (a few ulp) or 1e-13 relative
(450 ulp) at every step -- both far inside the 1e-6 rad of the general tolerance (compare.py),
which applies after a reading differs (the loop then acts on the difference: quantization).
"""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

K = 2.0
REPLAY = "build/double/ulp_replay"
REPLAY_LIBM_UP = "build/double/ulp_replay_libm_up"


def replay(exe: Path, psi_0: float, tau: np.ndarray, up: bool = False) -> np.ndarray:
    """psi [rad] at each control instant of the plant driven by the torques tau [N m]."""
    text = "\n".join(repr(float(v)) for v in tau) + "\n"
    out = subprocess.run([str(exe), repr(float(psi_0)), "1" if up else "0"], input=text, capture_output=True,
                         text=True, check=True).stdout
    return np.array([float(v) for v in out.split()])


def envelope(host: dict, root: Path) -> np.ndarray:
    """S_tau + S_libm [rad] of a double host run (read_run), per control instant."""
    psi = host["psi"]
    exact = replay(root / REPLAY, psi[0], host["tau_w"])
    if not np.array_equal(exact, psi):
        raise AssertionError("the replay of the host's torques does not reproduce its psi: "
                             "the envelope would not be this run's")
    s_tau = np.abs(replay(root / REPLAY, psi[0], host["tau_w"], up=True) - psi)
    s_libm = np.abs(replay(root / REPLAY_LIBM_UP, psi[0], host["tau_w"]) - psi)
    return s_tau + s_libm


def first_reading_difference(target: dict, host: dict) -> int:
    """Index of the first control instant whose sensor readings differ (the rate estimate is the gyro
    count, the wheel-rate estimate the encoder counts): len(t) if none does."""
    differ = (target["dpsi_est"] != host["dpsi_est"]) | (target["dtheta_w_est"] != host["dtheta_w_est"])
    return int(np.argmax(differ)) if np.any(differ) else len(host["t"])


def rounding_excess(target: dict, host: dict, env: np.ndarray) -> dict:
    """max |psi_target - psi_host| / (K env + ulp(psi_host)) before the first differing reading
    (< 1: within the rounding envelope), and that index."""
    k = first_reading_difference(target, host)
    d = np.abs(target["psi"][:k] - host["psi"][:k])
    tol = K * env[:k] + np.spacing(np.abs(host["psi"][:k]))
    return {"excess": float(np.max(d / tol)) if k else 0.0, "first_reading_difference": k}
