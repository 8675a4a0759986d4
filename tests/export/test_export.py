"""The ONNX graph and the C header reproduce the Python model's predict to 1e-12."""

from __future__ import annotations

import shutil
import subprocess
import sys
import warnings

import joblib
import numpy as np
import pytest
from sklearn.linear_model import Ridge
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from phantom_ctrl.errors import ConfigError, ModelError, NotFittedError
from phantom_ctrl.export import c_header_text, feed_forward, onnx_bytes, onnx_model
from phantom_ctrl.learning import BayesianMLPRegressor, make_fnn
from phantom_ctrl.learning.features import uses_joint_inputs

ort = pytest.importorskip("onnxruntime")
CC = shutil.which("cc") or shutil.which("gcc")

# The test program: reads rows of PHANTOM_NET_N_IN doubles, prints the outputs at full
# precision. It includes the header twice (include guard) and links with a second
# translation unit that includes it as well (everything in it is static).
MAIN_C = r"""
#include <stdio.h>
#include "net.h"
#include "net.h"
double other_unit(const double *in);
int main(void)
{
    double in[PHANTOM_NET_N_IN], out[PHANTOM_NET_N_OUT];
    int i;
    printf("%d %d\n", PHANTOM_NET_N_IN, PHANTOM_NET_N_OUT);
    for (;;) {
        for (i = 0; i < PHANTOM_NET_N_IN; ++i)
            if (scanf("%lf", &in[i]) != 1) return 0;
        phantom_net_forward(in, out);
        if (other_unit(in) != out[0]) return 3;
        for (i = 0; i < PHANTOM_NET_N_OUT; ++i) printf("%.17g ", out[i]);
        printf("\n");
    }
}
"""
OTHER_C = r"""
#include "net.h"
double other_unit(const double *in)
{
    double out[PHANTOM_NET_N_OUT];
    phantom_net_forward(in, out);
    return out[0];
}
"""


def run_onnx(data: bytes, X: np.ndarray) -> np.ndarray:
    session = ort.InferenceSession(data, providers=["CPUExecutionProvider"])
    return session.run(None, {session.get_inputs()[0].name: X})[0]


def run_c(header: str, X: np.ndarray, folder) -> tuple[tuple[int, int], np.ndarray]:
    """Compile the header into the test program and run it on X (strict C99, no warnings)."""
    (folder / "net.h").write_text(header)
    (folder / "main.c").write_text(MAIN_C)
    (folder / "other.c").write_text(OTHER_C)
    exe = folder / "net_test"
    subprocess.run([CC, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2",
                    "-o", str(exe), str(folder / "main.c"), str(folder / "other.c"), "-lm"],
                   check=True, capture_output=True, timeout=60)
    rows = "\n".join(" ".join(repr(float(v)) for v in row) for row in X)
    proc = subprocess.run([str(exe)], input=rows, capture_output=True, text=True, timeout=60,
                          check=True)
    lines = proc.stdout.strip().splitlines()
    sizes = tuple(int(v) for v in lines[0].split())
    return sizes, np.array([[float(v) for v in line.split()] for line in lines[1:]])


def test_onnx_graph_reproduces_predict(models, kind, probe, reproduces):
    model = models(kind)
    net = feed_forward(model)
    X = probe(net.n_in)
    data = onnx_bytes(net)
    reproduces(run_onnx(data, X), model.predict(X))
    reproduces(run_onnx(data, X[:1]), model.predict(X[:1]))  # the batch size is free


@pytest.mark.skipif(CC is None, reason="no C compiler (cc or gcc) on PATH")
def test_c_header_reproduces_predict(models, kind, probe, reproduces, tmp_path):
    model = models(kind)
    net = feed_forward(model)
    X = probe(net.n_in)
    sizes, out = run_c(c_header_text(net), X, tmp_path)
    want = np.asarray(model.predict(X))
    assert sizes == (X.shape[1], 1 if want.ndim == 1 else want.shape[1])
    reproduces(out, want)


def test_onnx_names_units_and_float64(models, kind):
    onnx = pytest.importorskip("onnx")
    net = feed_forward(models(kind))
    model = onnx_model(net)
    (inp,), (out,) = model.graph.input, model.graph.output
    joint = uses_joint_inputs(models(kind))
    assert net.uses_joints == joint and (net.n_in, net.n_joints) == ((12, 3) if joint else
                                                                     (net.n_in, 0))
    assert (inp.name, out.name) == ("x_xdot_q_qdot" if joint else "x_xdot", "tau_int")
    assert ("[rad]" in inp.doc_string and "[rad/s]" in inp.doc_string) == joint
    assert inp.type.tensor_type.elem_type == out.type.tensor_type.elem_type == \
        onnx.TensorProto.DOUBLE
    assert inp.type.tensor_type.shape.dim[0].dim_param == "batch"
    assert "[m]" in inp.doc_string and "[m/s]" in inp.doc_string
    assert "[N·m]" in out.doc_string
    floats = [t for t in model.graph.initializer if t.data_type == onnx.TensorProto.FLOAT]
    assert not floats
    onnx.checker.check_model(model, full_check=True)


def test_export_depends_only_on_the_model(models, tmp_path):
    model = models("cnn")
    joblib.dump(model, tmp_path / "model.joblib")
    copy = joblib.load(tmp_path / "model.joblib")
    assert onnx_bytes(feed_forward(copy)) == onnx_bytes(feed_forward(model))
    assert c_header_text(feed_forward(copy)) == c_header_text(feed_forward(model))


def test_network_arrays_are_read_only(models):
    net = feed_forward(models("mlp_two_layers"))
    arrays = [net.x_offset, net.x_gain, net.W_out, net.b_out, net.y_gain, net.y_offset]
    arrays += [a for layer in net.hidden for a in (layer.W, layer.b)]
    assert len(net.hidden) == 2
    assert not any(a.flags.writeable for a in arrays)


def test_narx_is_refused_by_name(narx):
    with pytest.raises(ModelError, match="NARX"):
        feed_forward(narx)


def _refused(case: str):
    X, y = np.eye(6), np.ones((6, 3))
    if case == "relu_mlp":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return make_fnn(activation="relu", max_iter=2).fit(X, y)
    if case == "pipeline":
        return Pipeline([("s", StandardScaler()), ("r", Ridge())]).fit(X, y)
    return Ridge().fit(X, y)


@pytest.mark.parametrize("case, word", [("ridge", "Ridge"), ("relu_mlp", "relu"),
                                        ("pipeline", "StandardScaler, Ridge")])
def test_other_estimators_are_refused_by_name(case, word):
    with pytest.raises(ModelError, match=word):
        feed_forward(_refused(case))


def test_an_unfitted_model_is_refused():
    with pytest.raises(NotFittedError):
        feed_forward(BayesianMLPRegressor())


def test_missing_onnx_names_the_extra_and_the_header_still_works(models, monkeypatch):
    net = feed_forward(models("fnn"))
    monkeypatch.setitem(sys.modules, "onnx", None)  # import onnx now raises ImportError
    with pytest.raises(ConfigError, match=r"phantom_ctrl\[export\]"):
        onnx_model(net)
    assert "phantom_net_forward" in c_header_text(net)
