"""The paper's cases and the compiled runs of them (build/runs/<precision>/)."""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

with open(ROOT / "params" / "wip.toml", "rb") as _f:
    _PARAMS = tomllib.load(_f)

# The [[case]]s of params/wip.toml -- Kimura's simulation case (Figs. 5-6)
# and experiment case (Figs. 9-10) -- which `make` runs (build/wip_cases.mk).
CASES = {c["name"]: {"psi_0": c["psi_0"], "t_f": c["t_f"], "t_end": c["t_end"]} for c in _PARAMS["case"]}
ORDERS = (5, 6)


def run_path(precision: str, case: str, order: int, runs: Path = ROOT / "build" / "runs") -> Path:
    return Path(runs) / precision / f"{case}_order{order}.csv"


def read_run(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


def at(run: dict, t: float) -> int:
    """Index of the sample at time t."""
    return int(np.argmin(np.abs(run["t"] - t)))


# The [[mismatch]] robots of params/wip.toml: order 6 on a robot whose true
# parameters are these factors times the model's: name -> (scale, lag, label, case).
MISMATCH = {m["name"]: (m["scale"], m["motor_lag"], m["label"], m["case"]) for m in _PARAMS.get("mismatch", [])}


def mismatch_path(name: str, runs: Path = ROOT / "build" / "runs") -> Path:
    return Path(runs) / "double" / f"mismatch_{name}.csv"
