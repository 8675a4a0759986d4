"""SimSettings: the timing and integration settings, the ``sim:`` config section (one type)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from phantom_ctrl.components import Strict

__all__ = ["SimSettings"]


class SimSettings(Strict):
    """Timing and integration settings: the ``sim:`` section and what the engines read.

    Attributes:
        duration: Simulated time [s].
        dt: Control period [s] (1 kHz in the paper).
        substeps: Plant integration substeps per control period.
        integrator: ``"semi_implicit_euler"`` or ``"rk4"``.
        log_every: Log a row every this many control periods (10 → 100 Hz).
        seed: Seed of the run's random generator (disturbances, trajectories).
        saturate: Clip the commanded torque to the plant's effort limits.
        divergence_margin: A joint this far past its limit [rad] counts as divergence.
        engine: ``"auto"`` (the compiled loop when every component has a compiled form, see
            :mod:`phantom_ctrl.sim.compiled`; NumPy otherwise), ``"compiled"`` or ``"numpy"``.
        threads: Threads over which the compiled loop spreads the runs of a batch (0: one
            per core); the runs are independent, so the result does not depend on it.

    Raises:
        pydantic.ValidationError: On an invalid value, naming it, when built in Python; in a
            config, :func:`~phantom_ctrl.sim.config.parse_config` reports it as a ConfigError.
    """

    duration: float = Field(20.0, gt=0)
    dt: float = Field(1e-3, gt=0, le=0.1)
    substeps: int = Field(1, ge=1, le=1000)
    integrator: Literal["semi_implicit_euler", "rk4"] = "semi_implicit_euler"
    log_every: int = Field(10, ge=1)
    seed: int = Field(0, ge=0)
    saturate: bool = False
    divergence_margin: float = Field(1.0, ge=0)
    engine: Literal["auto", "compiled", "numpy"] = "auto"
    threads: int = Field(1, ge=0)

    @property
    def n_periods(self) -> int:
        """Number of control periods in the horizon."""
        return int(round(self.duration / self.dt))
