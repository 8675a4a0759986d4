"""``python -m phantom_ctrl.export``: good runs write the files; bad input is one line, status 2."""

from __future__ import annotations

import subprocess
import sys

import joblib
import numpy as np
import pytest

from phantom_ctrl.commands.export import main


def assert_one_clean_line(err: str, word: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and word in lines[0], err
    assert "Traceback" not in err


def test_writes_both_files_and_nothing_else(models, tmp_path, capsys, probe):
    ort = pytest.importorskip("onnxruntime")
    model = models("fnn")
    joblib.dump(model, tmp_path / "model.joblib")
    status = main(["--model", str(tmp_path / "model.joblib"), "--onnx", str(tmp_path / "net.onnx"),
                   "--c-header", str(tmp_path / "net.h")])
    assert status == 0
    assert "[N·m]" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.joblib", "net.h", "net.onnx"]
    X = probe(6)
    session = ort.InferenceSession(str(tmp_path / "net.onnx"))
    np.testing.assert_allclose(session.run(None, {"x_xdot": X})[0], model.predict(X),
                               rtol=1e-12, atol=1e-12)
    assert "void phantom_net_forward(const double *in, double *out)" in \
        (tmp_path / "net.h").read_text()
    assert all((tmp_path / f).stat().st_mode & 0o444 == 0o444 for f in ("net.h", "net.onnx"))


def test_one_output_is_enough(models, tmp_path):
    joblib.dump(models("cnn"), tmp_path / "model.joblib")
    assert main(["--model", str(tmp_path / "model.joblib"), "--c-header",
                 str(tmp_path / "net.h")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.joblib", "net.h"]


def _model_file(case: str, folder, narx) -> str:
    path = folder / "model.joblib"
    if case == "narx":
        joblib.dump(narx, path)
    elif case == "not_a_model":
        joblib.dump({"weights": [1.0, 2.0]}, path)
    elif case == "not_joblib":
        path.write_bytes(b"this is not a joblib file")
    elif case == "unfitted":
        from phantom_ctrl.learning import CascadeForwardRegressor

        joblib.dump(CascadeForwardRegressor(), path)
    return str(path)


# (what the --model file holds, extra arguments, word the error line must name)
BAD = {
    "missing_model": ("absent", ["--onnx", "net.onnx"], "not found"),
    "narx": ("narx", ["--onnx", "net.onnx", "--c-header", "net.h"], "NARX"),
    "not_a_model": ("not_a_model", ["--c-header", "net.h"], "dict"),
    "not_joblib": ("not_joblib", ["--onnx", "net.onnx"], "cannot read"),
    "unfitted": ("unfitted", ["--c-header", "net.h"], "not fitted"),
    "no_output": ("narx", [], "--onnx FILE and/or --c-header FILE"),
    "same_file_twice": ("narx", ["--onnx", "net.out", "--c-header", "net.out"], "same file"),
    "missing_header_folder": ("narx", ["--onnx", "net.onnx", "--c-header", "no/such/net.h"],
                              "--c-header: folder does not exist"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_status_2_one_line_no_files(case, tmp_path, capsys, narx):
    content, extra, word = BAD[case]
    model = _model_file(content, tmp_path, narx)
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [a if a.startswith("--") else str(tmp_path / a) for a in extra]
    assert main(["--model", model, *args]) == 2
    assert_one_clean_line(capsys.readouterr().err, word)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_bad_input_as_a_subprocess(tmp_path, narx):
    model = _model_file("narx", tmp_path, narx)
    proc = subprocess.run(
        [sys.executable, "-m", "phantom_ctrl.export", "--model", model, "--onnx",
         str(tmp_path / "net.onnx")], capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert_one_clean_line(proc.stderr, "NARX")
    assert not (tmp_path / "net.onnx").exists()
