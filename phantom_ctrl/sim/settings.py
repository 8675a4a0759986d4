"""SimSettings: the timing and integration settings, the ``sim:`` config section (one type)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from phantom_ctrl.components import Strict

__all__ = ["SimSettings", "MAX_PERIODS", "MAX_LOG_FRACTION"]

#: Control periods a run may have: 10⁷ is 2.8 h simulated at 1 kHz; more is a typo (dt in
#: ns, duration in ms) or a run that would not finish in a working day.
MAX_PERIODS = 10**7
#: Share of the machine's available memory the log of a batch may take.
MAX_LOG_FRACTION = 0.5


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
            :mod:`phantom_ctrl.sim.core.compiled`; NumPy otherwise), ``"compiled"`` or ``"numpy"``.
        threads: Threads over which the compiled loop spreads the runs of a batch (0: one
            per core); the runs are independent, so the result does not depend on it.

    Limits: every value finite; ``duration / dt`` at most :data:`MAX_PERIODS` control
    periods (more would run absurdly long); ``log_every`` at most the number of periods (the
    log would be empty); the log of a batch within memory (:meth:`check_log_memory`).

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

    @model_validator(mode="after")
    def _check_horizon(self) -> SimSettings:
        periods = self.duration / self.dt
        if periods > MAX_PERIODS:
            raise ValueError(
                f"sim.duration / sim.dt = {self.duration:g} s / {self.dt:g} s = {periods:.3g} "
                f"control periods, more than {MAX_PERIODS:.0e}: it would run absurdly long")
        if self.n_periods < 1:
            raise ValueError(f"sim.duration {self.duration:g} s is shorter than one control "
                             f"period (sim.dt = {self.dt:g} s)")
        if self.log_every > self.n_periods:
            raise ValueError(
                f"sim.log_every = {self.log_every} is more than the {self.n_periods} control "
                f"periods of the run: the log would be empty")
        return self

    def log_bytes(self, n_runs: int, n_columns: int) -> int:
        """Memory of the log of ``n_runs`` runs with ``n_columns`` float64 columns [bytes]."""
        return (self.n_periods // self.log_every + 1) * n_runs * n_columns * 8

    def check_log_memory(self, n_runs: int, n_columns: int) -> None:
        """Refuse a log that would not fit in memory, naming its size.

        Raises:
            ConfigError: The log would take more than :data:`MAX_LOG_FRACTION` of the
                available memory.
        """
        from phantom_ctrl.errors import ConfigError

        need, free = self.log_bytes(n_runs, n_columns), _available_memory()
        if free is not None and need > MAX_LOG_FRACTION * free:
            raise ConfigError(
                f"sim: the log of {n_runs} run(s) over {self.duration:g} s every "
                f"{self.log_every} period(s) would take {need / 2**30:.3g} GiB, more than "
                f"half of the {free / 2**30:.3g} GiB available; shorten sim.duration or "
                f"raise sim.log_every")

    @property
    def n_periods(self) -> int:
        """Number of control periods in the horizon."""
        return int(round(self.duration / self.dt))


def _available_memory() -> int | None:
    """Available physical memory [bytes], or None where the OS does not say."""
    import os

    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None
