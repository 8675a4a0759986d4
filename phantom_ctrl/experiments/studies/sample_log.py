"""The sample logs shipped with the package: two short PHANToM runs, as a real robot logs them.

Free motion in the framework's training setting (the base config: impedance control with NDOB
compensation, 10 % model error, Stribeck friction, a seeded exciting trajectory), two runs
logged every control period and written in the formats ``python -m phantom_ctrl.learn``
reads (docs/learn_from_logs.md, "The sample logs"):

- ``<name>.csv``: the first run; columns ``t`` [s], ``q_i`` [rad], ``tau_cmd_i`` [N·m] (the
  torque commanded at that sample), rounded to ``digits`` significant digits, without
  velocities (as a driver that reads encoders logs: the learner differentiates the angles);
- ``<name>_bag/``: the second run as a ROS 2 bag (MCAP, the storage file zstd-compressed) of
  ``sensor_msgs/msg/JointState`` on ``topic`` with position and effort (the commanded
  torque) and an empty velocity, as many drivers publish it.

The repository's ``sample_logs/`` folder is this experiment's output
(``phantom-ctrl sim --config sample_log --out sample_logs``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.sim.config import SimConfig, parse_config

__all__ = ["Params", "SampleLogs", "run", "write"]


class Params(Strict):
    """What the sample logs hold.

    Attributes:
        duration: Length of each log [s].
        name: File stem: ``<name>.csv`` and ``<name>_bag``.
        digits: Significant digits of the CSV's values.
        topic: Topic of the bag's JointState messages.
        seed: Seed of the two exciting trajectories (runs 1 and 2 of the batch).
    """

    duration: float = Field(2.0, ge=1.0, le=10.0)
    name: str = Field("phantom_sample", pattern=r"^[A-Za-z0-9_-]+$")
    digits: int = Field(7, ge=4, le=17)
    topic: str = Field("/joint_states", min_length=1)
    seed: int = Field(1, ge=0)


@dataclass(frozen=True)
class SampleLogs:
    """The simulated batch and how long it took.

    Attributes:
        params: The parameters.
        log: Both runs, one row per control period (batch axis: run).
        joint_names: The robot's actuated joint names (the bag's ``name`` field).
        seconds: Wall time of the simulation [s].
    """

    params: Params
    log: RunLog
    joint_names: tuple[str, ...]
    seconds: float


def _config(params: Params, base: SimConfig) -> SimConfig:
    trajectory: Any = base.trajectory  # one of the registered trajectory sections
    if trajectory.type != "exciting":
        raise ConfigError("base.trajectory: the sample logs need type: exciting")
    if base.disturbances:
        raise ConfigError("base.disturbances: the sample logs are free motion; remove them")
    raw = base.model_dump(mode="json")
    raw["sim"] = dict(raw["sim"], duration=params.duration, log_every=1)
    raw["trajectory"] = dict(raw["trajectory"], n_runs=2, seed=params.seed)
    return parse_config(raw)


def run(params: Params, base: SimConfig, progress: bool = False) -> SampleLogs:
    """Simulate the two free-motion runs, logged every period."""
    from phantom_ctrl.sim.build import build

    start = time.perf_counter()
    cfg = _config(params, base)
    built = build(cfg, metadata={"config": cfg.model_dump(mode="json")})
    log = built.simulation.run(built.q0, built.v0, rng=np.random.default_rng(cfg.sim.seed),
                               progress=progress)
    names = tuple(built.simulation.plant.actuated_names)
    return SampleLogs(params, log, names, time.perf_counter() - start)


def _size(path: Path) -> int:
    files = path.rglob("*") if path.is_dir() else [path]
    return sum(f.stat().st_size for f in files if f.is_file())


def write(result: SampleLogs, out: Path) -> str:
    """``<name>.csv`` and ``<name>_bag/``; returns the summary lines."""
    from phantom_ctrl.io.writers import write_bag, write_csv

    p, log = result.params, result.log
    t = np.array(log.t)
    q, tau = np.asarray(log["q"]), np.asarray(log["tau_cmd"])
    csv = write_csv(out / f"{p.name}.csv", t, q[:, 0], None, tau[:, 0],
                    float_format=f"%.{p.digits}g")
    bag = write_bag(out / f"{p.name}_bag", t, q[:, 1], None, tau[:, 1],
                    list(result.joint_names), storage="mcap", topic=p.topic, compress=True)
    rate = 1.0 / float(np.median(np.diff(t)))
    return "\n".join([
        f"{csv.name}: {t.size} rows, {t[-1] - t[0]:.3f} s at {rate:.0f} Hz (t, q_i, "
        f"tau_cmd_i), {_size(csv) / 1e3:.0f} kB",
        f"{bag.name}: {t.size} JointState messages on {p.topic} ({', '.join(result.joint_names)};"
        f" position, effort), {_size(bag) / 1e3:.0f} kB",
        f"simulated in {result.seconds:.1f} s",
    ])
