"""Column-wise min-max scaling to [-1, 1], as MATLAB's ``removeconstantrows`` + ``mapminmax``.

MATLAB scales every row of its (features x samples) matrices with
``y = (ymax - ymin) (x - xmin) / (xmax - xmin) + ymin`` and ``[ymin, ymax] = [-1, 1]``
(docs/algorithms.md §4). Here samples are rows and features are columns, so the map is column-wise.
A constant column (``xmax == xmin``) maps to 0 without a division, which is what
``removeconstantrows`` achieves by removing it; on the way back it returns the constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["MapMinMax"]


@dataclass(frozen=True)
class MapMinMax:
    """A fitted affine map ``x = gain * x_scaled + offset`` per column.

    Attributes:
        offset: Column mid-range ``(xmax + xmin) / 2``, shape ``(n_columns,)``, in data units.
        gain: Column half-range ``(xmax - xmin) / 2``, shape ``(n_columns,)``, in data units;
            0 for a constant column. This is the reverse-mapminmax gain that the trainbr
            Jacobian carries per output.
    """

    offset: NDArray[np.float64]
    gain: NDArray[np.float64]

    @classmethod
    def fit(cls, data: NDArray[np.float64]) -> MapMinMax:
        """Fit the map to the column ranges of ``data`` (shape ``(n_samples, n_columns)``)."""
        lo, hi = data.min(axis=0), data.max(axis=0)
        return cls._frozen(0.5 * (hi + lo), 0.5 * (hi - lo))

    @classmethod
    def identity(cls, n_columns: int) -> MapMinMax:
        """Return the identity map (used when scaling is switched off)."""
        return cls._frozen(np.zeros(n_columns), np.ones(n_columns))

    @classmethod
    def _frozen(cls, offset: NDArray[np.float64], gain: NDArray[np.float64]) -> MapMinMax:
        offset, gain = np.array(offset, dtype=float), np.array(gain, dtype=float)
        offset.setflags(write=False)
        gain.setflags(write=False)
        return cls(offset=offset, gain=gain)

    @property
    def constant(self) -> NDArray[np.bool_]:
        """Mask of the constant columns (``gain == 0``)."""
        return self.gain == 0.0

    def transform(self, data: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map data units to [-1, 1]; constant columns go to 0."""
        safe = np.where(self.constant, 1.0, self.gain)
        return np.where(self.constant, 0.0, (data - self.offset) / safe)

    def inverse(self, scaled: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map [-1, 1] back to data units (constant columns return their constant)."""
        return scaled * self.gain + self.offset
