"""How every command-line tool ends on an error: one ``error: …`` line on stderr, status 2.

Each tool's ``main`` hands its work to :func:`run_guarded`, which catches the project's errors
(:class:`~phantom_ctrl.errors.PhantomCtrlError`, and any other kinds the tool names with their
wording), prints one line and returns the exit status; Ctrl-C (or SIGTERM inside
:func:`~phantom_ctrl.io.output.handle_sigterm`) ends as :func:`interrupted` says.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping

from phantom_ctrl.errors import PhantomCtrlError

__all__ = ["BAD_INPUT", "error", "first_line", "interrupted", "run_guarded"]

#: The exit status of a bad config, log, model or output folder.
BAD_INPUT = 2

#: The wording of a caught error: its ``error: …`` line without the prefix.
Describe = Callable[[BaseException], str]


def error(message: str, status: int = BAD_INPUT) -> int:
    """Print ``error: message`` on stderr; return ``status``."""
    print(f"error: {message}", file=sys.stderr)
    return status


def first_line(exc: BaseException) -> str:
    """The first line of an error's message (its type's name if it has none)."""
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def interrupted(
    message: str | None = "interrupted", status: int | None = None
) -> Callable[[KeyboardInterrupt], int]:
    """What an interrupted tool does, for :func:`run_guarded`'s ``on_interrupt``.

    It prints ``error: message`` (None: nothing) and returns ``status``, by default 128 + the
    signal number (130 for Ctrl-C, 143 for SIGTERM).
    """

    def stop(exc: KeyboardInterrupt) -> int:
        code = 128 + getattr(exc, "signum", 2) if status is None else status
        return code if message is None else error(message, code)

    return stop


def run_guarded(
    body: Callable[[], int],
    *,
    describe: Describe = str,
    also: Mapping[type[BaseException], Describe] | None = None,
    on_interrupt: Callable[[KeyboardInterrupt], int] | None = None,
) -> int:
    """Run a tool's ``body`` (which returns the exit status) and turn its errors into one line.

    Args:
        body: The tool's work and its printed summary; returns the exit status.
        describe: The wording of a :class:`~phantom_ctrl.errors.PhantomCtrlError`.
        also: Further error kinds the tool reports the same way, each with its wording
            (the first kind that matches, in order).
        on_interrupt: What Ctrl-C (or SIGTERM turned into it) returns; None lets it
            propagate.

    Returns:
        The body's status, or :data:`BAD_INPUT` after an ``error: …`` line.
    """
    handlers: dict[type[BaseException], Describe] = {PhantomCtrlError: describe, **(also or {})}
    try:
        return body()
    except tuple(handlers) as exc:
        words = next(w for kind, w in handlers.items() if isinstance(exc, kind))
        return error(words(exc))
    except KeyboardInterrupt as exc:
        if on_interrupt is None:
            raise
        return on_interrupt(exc)
