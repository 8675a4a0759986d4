"""Export of a learned model to ONNX and to a dependency-free C99 header (docs/export.md).

- :func:`feed_forward`: a fitted fNN / cNN / mlp model as a :class:`FeedForwardNet`.
- :func:`onnx_model`, :func:`onnx_bytes`: the float64 ONNX graph (needs the ``export`` extra).
- :func:`c_header_text`: the C99 header text with ``phantom_net_forward``.
- :func:`load_model`, :func:`write_exports`: what ``python -m phantom_ctrl.export`` runs.

Names are imported lazily, so ``import phantom_ctrl.export`` does no work and ``onnx`` is only
imported when a graph is built.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from phantom_ctrl.export.c_header import c_header_text
    from phantom_ctrl.export.files import load_model, write_exports
    from phantom_ctrl.export.network import DenseLayer, FeedForwardNet, feed_forward
    from phantom_ctrl.export.onnx_graph import onnx_bytes, onnx_model

_API = {
    "DenseLayer": "phantom_ctrl.export.network",
    "FeedForwardNet": "phantom_ctrl.export.network",
    "feed_forward": "phantom_ctrl.export.network",
    "onnx_model": "phantom_ctrl.export.onnx_graph",
    "onnx_bytes": "phantom_ctrl.export.onnx_graph",
    "c_header_text": "phantom_ctrl.export.c_header",
    "load_model": "phantom_ctrl.export.files",
    "write_exports": "phantom_ctrl.export.files",
}

__all__ = [
    "DenseLayer",
    "FeedForwardNet",
    "c_header_text",
    "feed_forward",
    "load_model",
    "onnx_bytes",
    "onnx_model",
    "write_exports",
]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'phantom_ctrl.export' has no attribute {name!r}")
