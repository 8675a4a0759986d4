"""Validated identification configuration (pydantic), loaded from YAML.

Unknown keys, wrong types and out-of-range values raise :class:`ConfigError` naming the key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.sim.config import parse_config, read_yaml

__all__ = ["IdentificationConfig", "load_identification_config"]

Gain = float | list[float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RegressorCfg(_Strict):
    """Regressor columns: inertial set, armature handling, friction terms (ε [rad/s])."""

    inertial: Literal["full", "nonzero"] = "nonzero"
    armature: Literal["identify", "known"] = "identify"
    viscous: bool = True
    coulomb: bool = True
    offset: bool = False
    smooth_velocity: float | None = Field(None, gt=0)


class BaseCfg(_Strict):
    """QR base parameters: random states, seed, relative rank tolerance."""

    n_samples: int = Field(300, ge=1)
    seed: int = Field(0, ge=0)
    tol: float = Field(1e-8, gt=0, lt=1)


class ExcitationCfg(_Strict):
    """Fourier excitation design: limits [rad/s, rad/s²], margin [rad], search budget."""

    n_harmonics: int = Field(5, ge=2)
    base_frequency: float = Field(0.2, gt=0)
    v_max: Gain = 2.0
    a_max: Gain = 10.0
    margin: float = Field(0.1, ge=0)
    q_center: list[float] | None = None
    n_samples: int = Field(100, ge=3)
    criterion: Literal["cond", "logdet"] = "cond"
    n_random: int = Field(30, ge=1)
    n_restarts: int = Field(2, ge=0)
    maxiter: int = Field(30, ge=1)
    seed: int = Field(0, ge=0)


class TrueFrictionCfg(_Strict):
    """Friction of the simulated plant: Coulomb Fc [N·m], viscous Fv [N·m·s/rad], ε [rad/s]."""

    Fc: list[float]
    Fv: list[float]
    smooth_velocity: float | None = Field(None, gt=0)


class SimulatedDataCfg(_Strict):
    """Open-loop data on the designed excitation: τ = ID(θ, θ̇, θ̈) + friction + noise."""

    source: Literal["simulate"]
    duration: float = Field(20.0, gt=0)
    rate: float = Field(1000.0, gt=0)
    friction: TrueFrictionCfg | None = None
    noise_q: float = Field(0.0, ge=0)
    noise_tau: float = Field(0.0, ge=0)
    seed: int = Field(0, ge=0)


class LogDataCfg(_Strict):
    """A phantom_ctrl RunLog Parquet file (columns t, q_i, v_i, tau_cmd_i)."""

    source: Literal["log"]
    path: str
    run: int = Field(0, ge=0)
    torque: str = "tau_cmd"
    use_velocity: bool = True


DataCfg = Annotated[SimulatedDataCfg | LogDataCfg, Field(discriminator="source")]


class EstimationCfg(_Strict):
    """LS/WLS and data conditioning.

    ``state_cutoff`` [Hz] filters θ (or θ̇) before differentiation (default: ``cutoff``);
    ``cutoff`` [Hz] filters τ and the regressor columns in parallel; trim [s]; decimation;
    velocity threshold [rad/s]; optional Stribeck fit; consistency-check configurations.
    """

    method: Literal["ols", "wls"] = "wls"
    state_cutoff: float | None = Field(None, gt=0)
    differentiation: Literal["central", "forward"] = "central"
    cutoff: float | None = Field(None, gt=0)
    order: int = Field(4, ge=1, le=10)
    trim: float = Field(0.0, ge=0)
    decimate: int = Field(1, ge=1)
    velocity_threshold: float = Field(0.0, ge=0)
    stribeck: bool = False
    consistency_configs: int = Field(200, ge=1)


class ConsistentCfg(_Strict):
    """Physically consistent standard parameters by SDP (pseudo-inertia LMIs).

    ``margin`` ε: T J T ⪰ ε·1₄ per body, J scaled by the nominal body (dimensionless);
    ``prior_weight`` λ of the prior towards the URDF values (dimensionless, 1 = one body scale
    of standard deviation); ``solver``: an open-source conic solver.
    """

    margin: float = Field(1e-6, gt=0, lt=0.5)
    prior_weight: float = Field(1.0, ge=0)
    solver: Literal["CLARABEL", "SCS"] = "CLARABEL"


class IdentificationConfig(_Strict):
    """One identification run: robot, regressor, base, excitation, data, estimation, output.

    ``robot``: a robot name or URDF path, or a simulation config's ``robot:`` section (its
    ``joints``, ``locked``, ``base`` and ``inertia``; ``backend`` and ``q0`` are not used).
    ``consistent: null`` skips the SDP (the model then takes the minimal-norm standard
    parameters, which need not be physically consistent).
    """

    robot: str | RobotCfg = "phantom"
    regressor: RegressorCfg = Field(default_factory=RegressorCfg)
    base: BaseCfg = Field(default_factory=BaseCfg)
    excitation: ExcitationCfg | None = Field(default_factory=ExcitationCfg)
    data: DataCfg = Field(default_factory=lambda: SimulatedDataCfg(source="simulate"))
    estimation: EstimationCfg = Field(default_factory=EstimationCfg)
    consistent: ConsistentCfg | None = Field(default_factory=ConsistentCfg)
    output: str = "identified_model.yaml"


def load_identification_config(path: str | Path) -> IdentificationConfig:
    """Read and validate an identification config file.

    Raises:
        ConfigError: On a missing file, malformed YAML, an unknown key or a bad value.
    """
    return parse_config(read_yaml(path), IdentificationConfig)
