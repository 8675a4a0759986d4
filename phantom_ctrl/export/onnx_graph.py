"""The feed-forward network as a float64 ONNX graph (docs/export.md).

The graph takes the raw input (batch dimension symbolic) and does everything ``predict`` does:
the feature expansion of a FeatureRegressor, mapminmax normalisation, the tanh layers, the
direct cNN weights and the de-normalisation to τ [N·m]. It is built with the ``onnx`` package
(the ``export`` extra), imported only when a graph is asked for.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.export.network import FeedForwardNet

__all__ = ["INPUT_NAME", "JOINT_INPUT_NAME", "OUTPUT_NAME", "OPSET", "input_name", "onnx_model",
           "onnx_bytes"]

#: The input of a network on [x, ẋ]; :data:`JOINT_INPUT_NAME` that of one on [x, ẋ, q, q̇].
INPUT_NAME = "x_xdot"
JOINT_INPUT_NAME = "x_xdot_q_qdot"
OUTPUT_NAME = "tau_int"
OPSET = 17
_IR_VERSION = 8


def _onnx() -> Any:
    try:
        import onnx
    except ImportError:
        raise ConfigError("ONNX export needs the onnx package: "
                          "pip install 'phantom_ctrl[export]'") from None
    return onnx


class _Graph:
    """Nodes and float64 initialisers of one graph, with fresh intermediate names."""

    def __init__(self, onnx: Any):
        self.onnx = onnx
        self.nodes: list[Any] = []
        self.inits: list[Any] = []

    def const(self, name: str, value: Any) -> str:
        arr = np.asarray(value)
        arr = arr if arr.dtype == np.bool_ else arr.astype(np.float64)
        self.inits.append(self.onnx.numpy_helper.from_array(arr, name))
        return name

    def ints(self, name: str, values: list[int]) -> str:
        self.inits.append(self.onnx.numpy_helper.from_array(np.array(values, np.int64), name))
        return name

    def op(self, op_type: str, inputs: list[str], out: str, **attrs: Any) -> str:
        self.nodes.append(self.onnx.helper.make_node(op_type, inputs, [out], name=out, **attrs))
        return out


def input_name(net: FeedForwardNet) -> str:
    """The graph's input name: :data:`JOINT_INPUT_NAME` with joint features, else INPUT_NAME."""
    return JOINT_INPUT_NAME if net.uses_joints else INPUT_NAME


def _features(g: _Graph, net: FeedForwardNet) -> str:
    """The features [x | ẋ | tanh(ẋ / v0) | q | q̇ | tanh(q̇ / v0q) …] of the raw input."""
    inp = input_name(net)
    if net.features is None:
        return inp
    axes = g.ints("axis_1", [1])
    parts: dict[str, str] = {}
    if "x" in net.features:
        parts["x"] = g.op("Slice", [inp, g.ints("col_0", [0]), g.ints("col_3", [3]), axes], "x")
    if "xdot" in net.features or "tanh_xdot" in net.features:
        parts["xdot"] = g.op("Slice", [inp, g.ints("col_3_", [3]), g.ints("col_6", [6]), axes],
                             "xdot")
    if "tanh_xdot" in net.features:
        v0 = g.const("velocity_scale", net.velocity_scale)
        parts["tanh_xdot"] = g.op("Tanh", [g.op("Div", [parts["xdot"], v0], "xdot_by_v0")],
                                  "tanh_xdot")
    parts.update(_joint_parts(g, net, inp, axes))
    return g.op("Concat", [parts[f] for f in net.features], "features", axis=1)


def _joint_parts(g: _Graph, net: FeedForwardNet, inp: str, axes: str) -> dict[str, str]:
    """The joint blocks q = in[6 : 6+n], q̇ = in[6+n : 6+2n] and tanh(q̇ / v0q) that are used."""
    n, used = net.n_joints, set(net.features or ())
    parts: dict[str, str] = {}
    if "q" in used:
        parts["q"] = g.op("Slice", [inp, g.ints("col_6_", [6]), g.ints("col_6n", [6 + n]),
                                    axes], "q")
    if used & {"qdot", "tanh_qdot"}:
        parts["qdot"] = g.op("Slice", [inp, g.ints("col_6n_", [6 + n]),
                                       g.ints("col_6_2n", [6 + 2 * n]), axes], "qdot")
    if "tanh_qdot" in used:
        v0q = g.const("joint_velocity_scale", net.joint_velocity_scale)
        parts["tanh_qdot"] = g.op("Tanh", [g.op("Div", [parts["qdot"], v0q], "qdot_by_v0q")],
                                  "tanh_qdot")
    return parts


def _normalised(g: _Graph, net: FeedForwardNet, f: str) -> str:
    """z0 = (f − c_x) / g_x, 0 on constant training columns (mapminmax)."""
    constant = net.x_gain == 0.0
    safe = np.where(constant, 1.0, net.x_gain)
    diff = g.op("Sub", [f, g.const("x_offset", net.x_offset)], "x_centred")
    z0 = g.op("Div", [diff, g.const("x_gain", safe)], "x_divided")
    if net.clip:  # outside the training range the network holds its edge value
        z0 = g.op("Clip", [z0, g.const("x_low", -1.0), g.const("x_high", 1.0)], "x_clipped")
    if not constant.any():
        return z0
    return g.op("Where", [g.const("x_constant", constant), g.const("zero", 0.0), z0],
                "x_scaled")


def _layers(g: _Graph, net: FeedForwardNet, z0: str) -> str:
    """The tanh layers, the output layer, the direct cNN weights and the de-normalisation."""
    z = z0
    for k, layer in enumerate(net.hidden, start=1):
        pre = g.op("Gemm", [z, g.const(f"W{k}", layer.W), g.const(f"b{k}", layer.b)],
                   f"pre_{k}", transB=1)
        z = g.op("Tanh", [pre], f"hidden_{k}")
    y = g.op("Gemm", [z, g.const("W_out", net.W_out), g.const("b_out", net.b_out)],
             "y_layer", transB=1)
    if net.W_direct is not None:
        direct = g.op("MatMul", [z0, g.const("W_direct_T", net.W_direct.T)], "y_direct")
        y = g.op("Add", [y, direct], "y_scaled")
    y = g.op("Mul", [y, g.const("y_gain", net.y_gain)], "y_gained")
    return g.op("Add", [y, g.const("y_offset", net.y_offset)], OUTPUT_NAME)


def onnx_model(net: FeedForwardNet) -> Any:
    """The network as a checked ``onnx.ModelProto`` (opset :data:`OPSET`, float64).

    Input :func:`input_name` (batch, n_in), output :data:`OUTPUT_NAME` (batch, n_out) [N·m].

    Raises:
        ConfigError: When the ``onnx`` package is not installed.
    """
    onnx = _onnx()
    from phantom_ctrl import __version__

    helper, f64 = onnx.helper, onnx.TensorProto.DOUBLE
    g = _Graph(onnx)
    _layers(g, net, _normalised(g, net, _features(g, net)))
    doc = (f"phantom_ctrl {net.kind} network exported by phantom_ctrl.export: normalisation, "
           f"{len(net.hidden)} tanh hidden layer(s) and de-normalisation inside; "
           f"input {net.input_doc()}; output {net.output_doc()}")
    graph = helper.make_graph(
        g.nodes, f"phantom_net_{net.kind}",
        [helper.make_tensor_value_info(input_name(net), f64, ["batch", net.n_in],
                                       net.input_doc())],
        [helper.make_tensor_value_info(OUTPUT_NAME, f64, ["batch", net.n_out],
                                       net.output_doc())],
        initializer=g.inits, doc_string=doc,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="phantom_ctrl.export", producer_version=__version__,
                              doc_string=doc)
    model.ir_version = _IR_VERSION
    helper.set_model_props(model, {"kind": net.kind, "input": net.input_doc(),
                                   "output": net.output_doc()})
    onnx.checker.check_model(model, full_check=True)
    return model


def onnx_bytes(net: FeedForwardNet) -> bytes:
    """The serialised ONNX model (deterministic: the same network gives the same bytes)."""
    return bytes(onnx_model(net).SerializeToString())
