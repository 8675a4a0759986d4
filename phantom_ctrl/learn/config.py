"""The ``python -m phantom_ctrl.learn`` config: the robot, its estimate model, the observers.

The ``robot``, ``estimate`` and ``observers`` sections are the simulation config's own
(:mod:`phantom_ctrl.sim.config`), so the offline replay builds the same objects the simulator
builds; ``model`` is the framework's learned-model section
(:class:`~phantom_ctrl.learning.factory.ModelCfg`). See docs/learn_from_logs.md.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from phantom_ctrl.components import Strict
from phantom_ctrl.learning.factory import ModelCfg
from phantom_ctrl.model.estimate import EstimateCfg
from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.observers.base import ObserverCfg
from phantom_ctrl.sim.config import apply_overrides, parse_config, read_yaml

__all__ = ["LearnCfg", "load_learn_config"]


class LearnCfg(Strict):
    """Learning the internal-disturbance model from recorded logs.

    Attributes:
        robot: The robot the logs come from (as in a simulation config).
        estimate: The controller's estimate model M̂, Ŝ, ĝ the observers run on.
        observers: Observers replayed on every log (names or ``{name, params}``); the first
            one's estimate is the training target.
        model: The learned model (as in the framework experiment).
        topic: ROS 2 topic carrying ``sensor_msgs/msg/JointState`` in a bag.
        dt: Control period the logs are resampled onto and the observers run at [s].
        max_gap: A stamp interval longer than ``max_gap``·dt is a gap: it splits the log into
            segments and is never interpolated across [control periods].
        skip_s: Start-up transient of the replayed observer, dropped from the training rows
            at the start of every segment (kept in the dataset) [s].
        min_segment_s: Segments shorter than this are reported and not used [s].
        train_every: Every this many samples of a segment is a training row (10 at 1 kHz
            gives the framework's 100 Hz training rate); the dataset keeps every sample.
        velocity_cutoff: For logs without velocities: the cutoff [Hz] of the filter on the
            differenced angles, as the online estimator's (default the same 50 Hz); null =
            central differences.
    """

    robot: RobotCfg = Field(default_factory=RobotCfg)
    estimate: EstimateCfg = Field(default_factory=EstimateCfg)
    observers: list[ObserverCfg | str] = Field(default_factory=lambda: ["ndob"],  # type: ignore[arg-type]
                                               min_length=1)
    model: ModelCfg = Field(default_factory=ModelCfg)
    topic: str = Field("/joint_states", min_length=1)
    dt: float = Field(1e-3, gt=0, le=0.1)
    max_gap: float = Field(5.0, gt=1)
    skip_s: float = Field(0.2, ge=0)
    min_segment_s: float = Field(0.5, gt=0)
    train_every: int = Field(10, ge=1)
    velocity_cutoff: float | None = Field(50.0, gt=0)

    def observer_list(self) -> list[ObserverCfg]:
        """The observers, names promoted to ObserverCfg."""
        return [ObserverCfg(name=o) if isinstance(o, str) else o for o in self.observers]


def load_learn_config(path: str | Path, overrides: list[str] | None = None) -> LearnCfg:
    """Load and validate a learning config from YAML (ConfigError naming the key)."""
    return parse_config(apply_overrides(read_yaml(path), overrides or []), LearnCfg)
