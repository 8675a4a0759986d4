"""Reading a saved model and writing the exported files atomically (docs/export.md)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from phantom_ctrl.errors import ConfigError, ModelError
from phantom_ctrl.export.network import FeedForwardNet, feed_forward

__all__ = ["check_outputs", "load_model", "write_exports"]


def load_model(path: str | Path) -> Any:
    """Load a ``model.joblib`` as the framework writes it (a trusted file: joblib unpickles).

    Raises:
        ConfigError: When the file does not exist.
        ModelError: When it cannot be read as a joblib file.
    """
    import joblib

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"--model: file not found: {path}")
    try:
        return joblib.load(path)
    except Exception as exc:  # unpickling raises anything from EOFError to KeyError
        raise ModelError(f"--model: cannot read {path} as a joblib model file "
                         f"({type(exc).__name__})") from None


def _contents(net: FeedForwardNet, onnx: Path | None, header: Path | None) -> dict[Path, bytes]:
    out: dict[Path, bytes] = {}
    if onnx is not None:
        from phantom_ctrl.export.onnx_graph import onnx_bytes

        out[onnx] = onnx_bytes(net)
    if header is not None:
        from phantom_ctrl.export.c_header import c_header_text

        out[header] = c_header_text(net).encode("ascii")
    return out


def _write_all(contents: dict[Path, bytes]) -> None:
    """Write every file to a temporary sibling, then rename them all (no partial outputs)."""
    temps: list[tuple[str, Path]] = []
    try:
        for path, data in contents.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
            temps.append((tmp, path))
            os.fchmod(fd, 0o644)  # mkstemp's 0600 would make the exported files private
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        for tmp, path in temps:
            os.replace(tmp, path)
    except OSError as exc:
        raise ConfigError(f"cannot write the exported files: {exc}") from None
    finally:
        for tmp, _ in temps:
            Path(tmp).unlink(missing_ok=True)


def check_outputs(onnx: str | Path | None, c_header: str | Path | None) -> None:
    """Check the output paths before any work: at least one, distinct, in existing folders.

    Raises:
        ConfigError: Naming the option at fault.
    """
    paths = {"--onnx": onnx, "--c-header": c_header}
    if all(p is None for p in paths.values()):
        raise ConfigError("nothing to export: give --onnx FILE and/or --c-header FILE")
    if onnx is not None and c_header is not None and Path(onnx).resolve() == \
            Path(c_header).resolve():
        raise ConfigError(f"--onnx and --c-header are the same file: {onnx}")
    for flag, p in paths.items():
        if p is not None and not Path(p).parent.is_dir():
            raise ConfigError(f"{flag}: folder does not exist: {Path(p).parent}")


def write_exports(
    model: Any, onnx: str | Path | None = None, c_header: str | Path | None = None
) -> FeedForwardNet:
    """Export a fitted model to an ONNX file and/or a C header; nothing is written on error.

    Args:
        model: A fitted exportable model (see :func:`~phantom_ctrl.export.feed_forward`).
        onnx: Path of the ONNX file to write, or None.
        c_header: Path of the C header to write, or None.

    Returns:
        The exported network.

    Raises:
        ConfigError: No output asked for, an output folder that does not exist, or the
            ``onnx`` package missing.
        ModelError: A model kind that cannot be exported.
    """
    check_outputs(onnx, c_header)
    net = feed_forward(model)
    _write_all(_contents(net, None if onnx is None else Path(onnx),
                         None if c_header is None else Path(c_header)))
    return net
