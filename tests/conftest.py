"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from edl_sim_node.dynamics.model import Model, compile_model
from edl_sim_node.dynamics.simulator import Simulator
from msgs_config.scenario import scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config: pytest.Config) -> None:
    """One ROS domain per test run (parallel runs never cross-talk); discovery stays local."""
    import os

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 101))


def make_model(data: dict[str, Any], base_dir: Path | None = None) -> Model:
    sc = scenario_from_dict(data, source="<test>", base_dir=base_dir or ROOT)
    return compile_model(sc, "<test>")


def make_sim(data: dict[str, Any], **kw: Any) -> Simulator:
    return Simulator(make_model(data), **kw)


def vacuum(**extra: Any) -> dict[str, Any]:
    """Skeleton scenario: no gravity, no air, no rotation."""
    d: dict[str, Any] = {
        "name": "test",
        "environment": {"gravity": "off", "planet_rotation": False, "atmosphere": "off"},
        "integration": {"step_s": 1e-3, "end_time_s": 1.0},
        "bodies": [],
    }
    d.update(extra)
    return d


def rigid(name: str, mass: float = 10.0, I: tuple[float, float, float] = (1.0, 2.0, 3.0),
          r: tuple[float, float, float] = (0.0, 0.0, 0.0),
          v: tuple[float, float, float] = (0.0, 0.0, 0.0),
          q: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
          w: tuple[float, float, float] = (0.0, 0.0, 0.0), **kw: Any) -> dict[str, Any]:
    return {"name": name, "mass_kg": mass,
            "inertia_kg_m2": {"Ixx": I[0], "Iyy": I[1], "Izz": I[2]},
            "initial": {"inertial": {"position_m": list(r), "velocity_mps": list(v),
                                     "attitude_q_BN": list(q), "omega_BN_B_radps": list(w)}},
            **kw}


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def raw(data: bytes, msgtype: str) -> Any:
    """The typestore message object of CDR bytes (for checking the wire layout)."""
    from msgs_config.conversions import TYPESTORE

    return TYPESTORE.deserialize_cdr(data, msgtype)


def bits(a: Any) -> np.ndarray:
    """The IEEE-754 bit patterns of float64 values (bit-exact comparisons)."""
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def rand_vec(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random bit patterns that are finite doubles: exercises every mantissa bit."""
    while True:
        v = rng.integers(0, 2**64, size=n, dtype=np.uint64).view(np.float64)
        if np.all(np.isfinite(v)):
            return v
