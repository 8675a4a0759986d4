"""What a real robot's logger does to a 1 kHz signal: its stamps and the rows it writes.

The robot samples every control period k (time k·dt); the logging computer writes rows:

* each row is stamped with its period's time plus a small seeded **jitter**, uniform in
  ±``jitter`` [s] (the logger's clock against the robot's);
* at a few seeded **stalls** the logger drops ``dropped[j]`` consecutive samples, so that one
  interval is (dropped[j] + 1)·dt ± jitter long (a stall of 8 samples: ≈ 9 ms);
* with ``repeat_first``, the row of period 1 carries period 0's sample again under period 1's
  stamp (a driver that sends its first state twice).

Row r then holds the sample of period ``index[r]`` under the stamp ``t[r]``; the stamps start
at 0, increase strictly and tick in 0.1 µs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field, model_validator

from phantom_ctrl.components import Strict
from phantom_ctrl.errors import ConfigError

__all__ = ["StampsCfg", "Stamps", "logger_stamps"]

_EDGE = 0.05  # no stall in the first or last 5 % of the log
_DIGITS = 7  # the logger's clock ticks in 0.1 µs


class StampsCfg(Strict):
    """The logger: stamp jitter [s], the samples dropped at each stall, the repeated sample.

    Attributes:
        jitter: Half-width of the uniform stamp jitter [s], below a quarter period.
        dropped: Samples dropped at each stall (one stall per entry).
        repeat_first: Write period 0's sample again under period 1's stamp.
        seed: Seed of the jitter and of where the stalls fall.
    """

    jitter: float = Field(5e-5, ge=0)
    dropped: list[int] = Field(default_factory=lambda: [5, 5, 6, 8])
    repeat_first: bool = True
    seed: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _check(self) -> StampsCfg:
        if any(d < 1 for d in self.dropped):
            raise ValueError(f"dropped: every stall drops at least 1 sample, got {self.dropped}")
        return self


@dataclass(frozen=True)
class Stamps:
    """The rows a logger writes.

    Attributes:
        index: Period whose sample each row carries, shape (R,).
        t: Stamp of each row [s], shape (R,), strictly increasing from 0.
        repeated: Whether a row repeats the previous row's sample, shape (R,).
    """

    index: np.ndarray
    t: np.ndarray
    repeated: np.ndarray

    @property
    def intervals(self) -> np.ndarray:
        """Stamp intervals [s], shape (R − 1,)."""
        return np.diff(self.t)


def _stall_starts(n: int, dropped: list[int], rng: np.random.Generator) -> list[int]:
    """First dropped period of each stall: inside the middle 90 %, stalls 10 samples apart."""
    if not dropped:
        return []
    lo, hi = max(3, int(_EDGE * n)), int((1 - _EDGE) * n)
    need = sum(d + 10 for d in dropped)
    if hi - lo < 2 * need:
        raise ConfigError(f"params.stamps.dropped: {len(dropped)} stalls of {sum(dropped)} "
                          f"samples do not fit into a log of {n} samples")
    for _ in range(1000):  # the j-th stall (in time) drops dropped[j] samples
        starts = np.sort(rng.integers(lo, hi - max(dropped), len(dropped)))
        if np.all(starts[1:] > starts[:-1] + np.array(dropped[:-1]) + 10):
            return starts.tolist()
    raise ConfigError("params.stamps.dropped: no placement of the stalls found; use fewer")


def logger_stamps(n: int, dt: float, cfg: StampsCfg) -> Stamps:
    """The rows a logger writes of ``n`` samples taken every ``dt`` [s] (module docstring).

    Raises:
        ConfigError: If the jitter is not below dt/4 or the stalls do not fit.
    """
    if cfg.jitter >= 0.25 * dt:
        raise ConfigError(f"params.stamps.jitter: {cfg.jitter:g} s must be below a quarter "
                          f"period ({0.25 * dt:g} s)")
    rng = np.random.default_rng(cfg.seed)
    keep = np.ones(n, dtype=bool)
    for start, d in zip(_stall_starts(n, cfg.dropped, rng), cfg.dropped, strict=True):
        keep[start:start + d] = False
    slot = np.flatnonzero(keep)
    index = slot.copy()
    repeated = np.zeros(slot.size, dtype=bool)
    if cfg.repeat_first:
        index[1], repeated[1] = index[0], True  # period 1's row carries period 0's sample
    t = slot * dt + rng.uniform(-cfg.jitter, cfg.jitter, slot.size)
    return Stamps(index=index, t=np.round(t - t[0], _DIGITS), repeated=repeated)
