"""The ``python -m phantom_ctrl.learn`` config: the robot, its estimate model, the observers.

The ``robot``, ``estimate`` and ``observers`` sections are the simulation config's own
(:mod:`phantom_ctrl.sim.config`), so the offline replay builds the same objects the simulator
builds; ``model`` is the framework's learned-model section
(:class:`~phantom_ctrl.learning.factory.ModelCfg`). See docs/learn_from_logs.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator

from phantom_ctrl.components import Strict
from phantom_ctrl.learning.factory import ModelCfg
from phantom_ctrl.model.estimate import EstimateCfg
from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.observers.base import ObserverCfg
from phantom_ctrl.sim.config import apply_overrides, parse_config, read_yaml

__all__ = ["LearnCfg", "IdentifyCfg", "load_learn_config"]


class IdentifyCfg(Strict):
    """Identification of the estimate model from the training part of the logs.

    Base parameters of the robot's joint-torque regressor plus per-joint friction, fitted
    by least squares on zero-phase filtered data and made physically consistent (an SDP on
    the bodies' pseudo-inertias); see docs/learn_from_logs.md.

    Attributes:
        cutoff: Zero-phase Butterworth cutoff [Hz] of the velocities before they are
            differentiated into accelerations, and of τ and the regressor columns (parallel
            filtering).
        order: Butterworth order.
        method: ``wls`` (per-joint weights 1/σ̂_i) or ``ols``.
        trim_s: Samples this close to a segment's ends are not used (filter edges) [s].
        decimate: Every this many samples is a regression row.
        viscous: A viscous column per joint [N·m·s/rad].
        coulomb: A Coulomb column per joint, tanh(q̇/smooth_velocity) [N·m].
        offset: A constant torque column per joint [N·m] (with the Coulomb one it also fits
            an asymmetric Coulomb level).
        smooth_velocity: ε of the smooth sign tanh(q̇/ε) [rad/s]; null = sign(q̇); a list: the
            value of the list whose fit leaves the smallest weighted residual on the training
            data (the friction's shape is part of the fit).
        consistent: Physically consistent standard parameters (the SDP); false = the
            minimal-norm correction of the URDF's values (can be non-physical).
        margin: ε of the pseudo-inertia LMIs (dimensionless).
        prior_weight: λ of the prior towards the URDF's parameters (directions the data
            does not see).
        warn_condition: A warning when the regressor's condition number (unit-norm columns)
            is above this: the log excites the parameters poorly.
    """

    cutoff: float = Field(10.0, gt=0)
    order: int = Field(4, ge=1, le=10)
    method: Literal["ols", "wls"] = "wls"
    trim_s: float = Field(0.1, ge=0)
    decimate: int = Field(5, ge=1)
    viscous: bool = True
    coulomb: bool = True
    offset: bool = True
    smooth_velocity: float | list[float] | None = 0.02
    consistent: bool = True
    margin: float = Field(1e-6, ge=0)
    prior_weight: float = Field(1.0, ge=0)
    warn_condition: float = Field(1000.0, gt=1)

    @field_validator("smooth_velocity")
    @classmethod
    def _positive(cls, v: float | list[float] | None) -> float | list[float] | None:
        values = v if isinstance(v, list) else [] if v is None else [v]
        if (isinstance(v, list) and not v) or any(not x > 0 for x in values):
            raise ValueError("must be > 0 [rad/s], a non-empty list of such values, or null")
        return v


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
        torque: What the logs' ``tau_cmd_i`` hold: ``commanded`` (applied over the period
            after its stamp: the observers get the previous sample's) or ``measured`` (joint
            torque sensors, simultaneous with the state: the observers get the same sample's).
        add_gravity: The logged torque excludes gravity (Franka's commanded τ_d): ĝ(q) of the
            robot's URDF model is added to it.
        identify: Identify the estimate model from the training data first (null: use
            ``estimate`` as given, the paper's setting); the observers are then replayed on the
            identified model, friction included.
        holdout: The last fraction of each log in time is held out: never trained on, used to
            evaluate (``--holdout``).
        calibration: The last fraction of each training segment in time is kept from the
            network's fit; on it the network must lower the error of each joint (else that
            joint's output is zeroed: the estimate model alone there), and it calibrates the
            predictive std and out-of-domain threshold (0: none of this, calibrated in-sample).
    """

    robot: RobotCfg = Field(default_factory=RobotCfg)
    estimate: EstimateCfg = Field(default_factory=EstimateCfg)
    observers: list[ObserverCfg | str] = Field(default_factory=lambda: ["ndob"],  # type: ignore[arg-type]
                                               min_length=1)
    model: ModelCfg | None = Field(default_factory=ModelCfg)
    topic: str = Field("/joint_states", min_length=1)
    dt: float = Field(1e-3, gt=0, le=0.1)
    max_gap: float = Field(5.0, gt=1)
    skip_s: float = Field(0.2, ge=0)
    min_segment_s: float = Field(0.5, gt=0)
    train_every: int = Field(10, ge=1)
    velocity_cutoff: float | None = Field(50.0, gt=0)
    torque: Literal["commanded", "measured"] = "commanded"
    add_gravity: bool = False
    identify: IdentifyCfg | None = None
    holdout: float = Field(0.0, ge=0, lt=1)
    calibration: float = Field(0.0, ge=0, lt=1)

    def observer_list(self) -> list[ObserverCfg]:
        """The observers, names promoted to ObserverCfg."""
        return [ObserverCfg(name=o) if isinstance(o, str) else o for o in self.observers]


def load_learn_config(path: str | Path, overrides: list[str] | None = None) -> LearnCfg:
    """Load and validate a learning config (ConfigError naming the key).

    Args:
        path: A YAML file, or the name of a shipped config (``learn_phantom``) when no such
            file exists, as ``--config NAME``.
        overrides: ``key=value`` strings, as ``--set``.
    """
    from phantom_ctrl.resources import resolve_config

    return parse_config(apply_overrides(read_yaml(resolve_config(path)), overrides or []),
                        LearnCfg)
