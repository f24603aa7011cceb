"""The paper's cases and the compiled runs of them (build/runs/<precision>/)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

# Kimura: simulation case (Figs. 5-6) and experiment case (Figs. 9-10).
CASES = {
    "simulation": {"psi_0": -0.349, "t_f": 0.5, "t_end": 1.5},
    "experiment": {"psi_0": -0.253, "t_f": 1.5, "t_end": 3.0},
}
ORDERS = (5, 6)


def run_path(precision: str, case: str, order: int, runs: Path = ROOT / "build" / "runs") -> Path:
    return Path(runs) / precision / f"{case}_order{order}.csv"


def read_run(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def at(run: dict, t: float) -> int:
    """Index of the sample at time t."""
    return int(np.argmin(np.abs(run["t"] - t)))


# Model-mismatch runs (Makefile WIP_MISMATCH): the experiment case, order 6,
# on a robot whose true parameters are these factors times the model's.
MISMATCH = {
    "params": ({"M_g": 1.1, "l_g": 1.1}, 0.0, "M_g, l_g +10 %"),
    "inertia": ({"I_yy": 1.2}, 0.0, "I_yy +20 %"),
    "friction": ({"c_w": 3.0}, 0.0, "c_w x3"),
    "lag": ({}, 0.01, "motor lag 10 ms"),
    "all": ({"M_g": 1.1, "l_g": 1.1, "I_yy": 1.2, "c_w": 3.0}, 0.01, "all of these"),
}


def mismatch_path(name: str, runs: Path = ROOT / "build" / "runs") -> Path:
    return Path(runs) / "double" / f"mismatch_{name}.csv"
