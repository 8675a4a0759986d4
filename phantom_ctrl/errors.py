"""One exception hierarchy for phantom_ctrl.

Every error the library raises on purpose derives from :class:`PhantomCtrlError`, so a caller
(or the CLI) can catch the whole family and print one clear line. Its warnings derive from
:class:`PhantomCtrlWarning`.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "PhantomCtrlError",
    "ConfigError",
    "ModelError",
    "FrameNotFound",
    "ShapeError",
    "NonFiniteError",
    "GainError",
    "DivergenceError",
    "NotFittedError",
    "LogError",
    "OutputError",
    "LogFormatError",
    "PhantomCtrlWarning",
    "ModelWarning",
]


class PhantomCtrlError(Exception):
    """Base class of every phantom_ctrl error."""


class ConfigError(PhantomCtrlError, ValueError):
    """A configuration is malformed, has an unknown key, a wrong type or an out-of-range value."""


class ModelError(PhantomCtrlError):
    """A robot model cannot be loaded or is inconsistent (missing/malformed URDF, bad coupling)."""


class FrameNotFound(ModelError, KeyError):
    """A named frame does not exist in the model.

    Attributes:
        frame: The frame that was asked for.
        available: The frames the model has.
    """

    def __init__(self, frame: str, available: Iterable[str]):
        self.frame = frame
        self.available = tuple(available)
        super().__init__(frame)

    def __str__(self) -> str:
        return f"frame {self.frame!r} not found; available frames: {', '.join(self.available)}"


class ShapeError(PhantomCtrlError, ValueError):
    """An array has the wrong shape or contains NaN/inf."""


class NonFiniteError(ShapeError):
    """An array that must be finite holds NaN or inf (or is complex where real is needed)."""


class GainError(PhantomCtrlError, ValueError):
    """A gain or physical parameter is invalid (negative, wrong shape, unstable)."""


class DivergenceError(PhantomCtrlError):
    """A simulation diverged (NaN state or a joint far past its limit).

    Attributes:
        t: Simulated time [s] at which divergence was detected.
        message: What diverged (without the time).
        note: What the checks before the first period saw (the closest to failing), or None.
    """

    def __init__(self, message: str, t: float, note: str | None = None):
        self.t, self.message, self.note = t, message, note
        tail = "" if note is None else f"; {note}"
        super().__init__(f"{message} at t = {t:.3f} s{tail}")

    def noted(self, note: str) -> DivergenceError:
        """The same divergence with ``note`` appended."""
        return DivergenceError(self.message, self.t, note)

    # The wording of each kind of divergence, one place for both engines.

    @classmethod
    def non_finite_state(cls, t: float) -> DivergenceError:
        """A NaN or infinite joint state at time ``t`` [s]."""
        return cls("simulation diverged: non-finite state", t)

    @classmethod
    def past_limits(
        cls, t: float, run: int, joint: int, q: float, lower: float, upper: float
    ) -> DivergenceError:
        """Joint ``joint`` (0-based) of run ``run`` at ``q`` [rad], far past its limits."""
        return cls(
            f"simulation diverged: run {run} joint {joint + 1} at {q:.3f} rad is far past "
            f"its limits [{lower:.3f}, {upper:.3f}] rad", t)

    @classmethod
    def non_finite_torque(cls, t: float) -> DivergenceError:
        """The impedance law gave a NaN or infinite torque at time ``t`` [s]."""
        return cls(
            "impedance controller diverged: non-finite torque (singular task Jacobian? "
            "set controller.singular_damping > 0)", t)


class NotFittedError(PhantomCtrlError, ValueError):
    """A learned model was used before it was fitted."""


class LogError(PhantomCtrlError, ValueError):
    """A recorded log cannot be used (missing columns or joints, NaN, time going backwards)."""


class OutputError(PhantomCtrlError):
    """An output folder cannot be used: not writable, a file, or a foreign folder.

    A non-empty folder the toolkit did not write is refused rather than emptied.
    """


class LogFormatError(PhantomCtrlError, ValueError):
    """A file is not a phantom_ctrl log: not Parquet, or missing the columns a log has."""


class PhantomCtrlWarning(UserWarning):
    """Base class of the warnings phantom_ctrl issues.

    The command-line tools print them as ``warning: …`` lines instead.
    """


class ModelWarning(PhantomCtrlWarning):
    """A robot model loaded, but something in it is doubtful.

    E.g. a CAD inertia that is not physically consistent: the message names the link, the
    values and the choices.
    """
