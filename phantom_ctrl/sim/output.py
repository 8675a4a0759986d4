"""Atomic output folders: everything is written to a temporary sibling and moved at the end.

A run that fails leaves no partial files behind, and existing files of other names in the
output folder are never touched.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

__all__ = ["atomic_output", "write_json", "write_metrics", "write_yaml"]


@contextmanager
def atomic_output(out: str | Path) -> Iterator[Path]:
    """Yield a temporary folder; on success its files are moved into ``out``."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for item in sorted(tmp.iterdir()):
            target = out / item.name
            if target.is_dir() and item.is_dir():
                shutil.rmtree(target)
            item.replace(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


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
