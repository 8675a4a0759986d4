"""Output folders: checked before the work, written aside, swapped in whole on success.

:func:`atomic_output` is the one way a command writes its outputs. Before any work it checks
``--out``: a regular file, an unwritable parent, or a non-empty folder that the toolkit did not
write (it carries no :data:`MANIFEST`) is an :class:`~phantom_ctrl.errors.OutputError`, so
``--out .`` or ``--out ~`` can never empty a user's folder. The work writes into a temporary
folder beside ``--out``; on success a manifest marks it as an output folder and it replaces
``--out`` whole, so a folder that held an earlier run's outputs afterwards holds exactly this
run's. On an error, Ctrl-C (SIGINT) or SIGTERM the earlier contents are untouched and no
temporary folder remains. :func:`claim_output` is the same check for a folder that is written
in place and resumed (a sweep's store).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from phantom_ctrl.errors import OutputError

__all__ = ["MANIFEST", "Interrupted", "atomic_output", "claim_output", "check_output",
           "handle_sigterm",
           "write_json", "write_metrics", "write_yaml"]

#: The file that marks a folder as a phantom_ctrl output folder (JSON: tool, kind, version).
MANIFEST = ".phantom_ctrl-output.json"


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or SIGINT) arrived while an output folder was open; ``signum`` says which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"interrupted by signal {signum}")


def _is_output(path: Path) -> bool:
    try:
        return json.loads((path / MANIFEST).read_text()).get("tool") == "phantom_ctrl"
    except (OSError, ValueError, AttributeError):
        return False


def check_output(out: str | Path) -> Path:
    """Refuse an ``--out`` that cannot be (re)placed; return it as an absolute path.

    Raises:
        OutputError: ``out`` is a file, is (or contains) the current folder, or is a
            non-empty folder without the manifest; or a parent is a file.
    """
    out = Path(out).expanduser().absolute()
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: is a file, not a folder")
    here = Path.cwd().resolve()
    if out.exists() and (out.resolve() == here or out.resolve() in here.parents):
        raise OutputError(f"--out {out}: is the current folder or holds it; name a subfolder")
    if out.is_dir() and any(out.iterdir()) and not _is_output(out):
        raise OutputError(f"--out {out}: folder is not empty and was not written by "
                          f"phantom_ctrl (no {MANIFEST}); refusing to replace it")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(f"--out {out}: {parent} is a file, not a folder")
            break
    return out


def _make_parents(out: Path) -> list[Path]:
    """Create the missing parents of ``out``; return the ones created (deepest first)."""
    missing = [p for p in out.parents if not p.exists()]
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot create {out.parent}: {exc.strerror}") from None
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for p in folders:
        try:
            p.rmdir()
        except OSError:
            return


@contextmanager
def handle_sigterm() -> Iterator[None]:
    """Within the block SIGTERM raises :class:`Interrupted`, as Ctrl-C raises its error.

    So ``finally`` clauses and cleanups run on either signal; main thread only.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise Interrupted(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _manifest(folder: Path, kind: str) -> None:
    from phantom_ctrl import __version__

    write_json(folder / MANIFEST, {"tool": "phantom_ctrl", "kind": kind, "version": __version__})


def _sibling(out: Path, tag: str) -> Path:
    """A new empty hidden folder beside ``out`` (mode from the umask, unlike mkdtemp)."""
    for _ in range(100):
        path = out.parent / f".{out.name}.{tag}-{secrets.token_hex(4)}"
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {out}")


def _swap(tmp: Path, out: Path) -> None:
    """Put ``tmp`` at ``out``; an earlier output folder there is moved aside, then deleted."""
    old = None
    if out.exists() and any(out.iterdir()):
        old = _sibling(out, "old")
        out.replace(old / out.name)
    elif out.exists():
        out.rmdir()
    try:
        tmp.replace(out)
    except BaseException:
        if old is not None:
            (old / out.name).replace(out)
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextmanager
def atomic_output(out: str | Path, kind: str = "run") -> Iterator[Path]:
    """Check ``out``, yield a temporary folder beside it, and swap it in on success.

    Enter it before the work starts: the check and the temporary folder (which proves the
    location writable) come first. On any exception, SIGINT or SIGTERM (re-raised as
    :class:`Interrupted`) the temporary folder and any parents created are removed and
    ``out`` is untouched.

    Args:
        out: The output folder.
        kind: What wrote it (``"run"``, ``"experiment"``, ``"identification"`` ...), recorded
            in the manifest.

    Raises:
        OutputError: See :func:`check_output`; or the parent is not writable.
    """
    out = check_output(out)
    created = _make_parents(out)
    try:
        tmp = _sibling(out, "tmp")
    except OSError as exc:
        _remove_empty(created)
        raise OutputError(f"--out {out}: cannot write in {out.parent}: {exc.strerror}") from None
    try:
        with handle_sigterm():
            yield tmp
            _manifest(tmp, kind)
            _swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_empty(created)
        raise


def claim_output(out: str | Path, kind: str) -> Path:
    """Check ``out`` and mark it as an output folder that is written in place and resumed.

    A sweep keeps its records in ``out`` so that a rerun resumes; this makes the same
    refusals as :func:`atomic_output` (before any work) and writes the manifest at once.

    Raises:
        OutputError: See :func:`check_output`; or ``out`` cannot be created or written.
    """
    out = check_output(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not _is_output(out):
            _manifest(out, kind)
    except OSError as exc:
        raise OutputError(f"--out {out}: cannot write: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise OutputError(f"--out {out}: not writable")
    return out


def write_json(path: Path, data: Any) -> Path:
    """Write JSON with sorted keys (units live in the key names)."""
    path.write_text(json.dumps(data, indent=2, sort_keys=True, default=float) + "\n")
    return path


def write_metrics(out: Path, table: str, metrics: Any) -> None:
    """An experiment's metrics: the Markdown table as metrics.md, the values as metrics.json."""
    (out / "metrics.md").write_text(table + "\n")
    write_json(out / "metrics.json", metrics)


def write_yaml(path: Path, data: Any) -> Path:
    """Write YAML in block style."""
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
