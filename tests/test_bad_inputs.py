"""Malformed inputs across the CLIs and the API: each is refused before any work, with one line.

One test per kind of bad input a new user tried (the issue's table), plus the refusals that
protect a user's folders. Runs are short (``sim.duration`` 0.05-0.3 s).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from phantom_ctrl.commands.sim import main
from phantom_ctrl.errors import LogFormatError, ModelError, NonFiniteError, OutputError
from phantom_ctrl.io.log import read_log
from phantom_ctrl.io.output import MANIFEST, atomic_output
from phantom_ctrl.model.loading import PHANTOM_URDF, load_phantom, load_robot

SHORT = {"sim": {"duration": 0.1}}


def write(folder, content, name="cfg.yaml"):
    path = folder / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
    return str(path)


def one_error_line(err: str, *words: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def refused(capsys, argv, *words, status=2, cli=main) -> str:
    assert cli(argv) == status
    return one_error_line(capsys.readouterr().err, *words)


def earlier_output(folder, files=("old.txt",)):
    """A folder as an earlier run left it: the manifest and some files."""
    folder.mkdir(parents=True)
    (folder / MANIFEST).write_text(json.dumps({"tool": "phantom_ctrl", "kind": "run"}))
    for f in files:
        (folder / f).write_text("earlier")
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def contents(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def no_work(monkeypatch):
    """Make the simulation fail loudly if it is ever built (the check must come first)."""
    import phantom_ctrl.sim.build as build

    def fail(*a, **k):
        raise AssertionError("the work started before --out was checked")

    monkeypatch.setattr(build, "build", fail)


# --- the output location ------------------------------------------------------------------


def test_out_below_a_regular_file_is_refused_before_the_simulation(tmp_path, capsys,
                                                                   monkeypatch):
    no_work(monkeypatch)
    (tmp_path / "file").write_text("x")
    refused(capsys, ["--config", write(tmp_path, SHORT), "--out", str(tmp_path / "file" / "o"),
                     "--quiet"], "is a file")
    refused(capsys, ["--config", write(tmp_path, SHORT), "--out", str(tmp_path / "file"),
                     "--quiet"], "is a file")


def test_out_below_a_file_is_refused_before_an_experiment_runs(tmp_path, capsys, monkeypatch):
    import phantom_ctrl.experiments.paper.fig3_observers as fig3

    monkeypatch.setattr(fig3, "run", lambda *a, **k: pytest.fail("experiment ran"))
    (tmp_path / "file").write_text("x")
    cfg = write(tmp_path, {"experiment": "fig3_observers"})
    refused(capsys, ["--config", cfg, "--out", str(tmp_path / "file" / "o"), "--quiet"],
            "is a file")


def test_out_below_a_file_is_refused_before_identification_runs(tmp_path, capsys,
                                                                monkeypatch):
    import phantom_ctrl.commands.identify as ident

    monkeypatch.setattr(ident, "run_identification", lambda *a: pytest.fail("work ran"))
    (tmp_path / "file").write_text("x")
    argv = ["--config", "configs/identification_phantom.yaml", "--out",
            str(tmp_path / "file" / "o")]
    refused(capsys, argv, "is a file", cli=ident.main)


def test_an_unwritable_out_location_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    import phantom_ctrl.io.output as output

    def denied(out, tag):
        raise PermissionError(13, "Permission denied")

    no_work(monkeypatch)
    monkeypatch.setattr(output, "_sibling", denied)
    refused(capsys, ["--config", write(tmp_path, SHORT), "--out", str(tmp_path / "a" / "o"),
                     "--quiet"], "cannot write", "Permission denied")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml"]  # parents removed


@pytest.mark.parametrize("where", ["cwd", "foreign"])
def test_a_users_folder_is_never_emptied(tmp_path, capsys, monkeypatch, where):
    no_work(monkeypatch)
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "thesis.tex").write_text("precious")
    cfg = write(tmp_path, SHORT)
    if where == "cwd":
        monkeypatch.chdir(folder)
        refused(capsys, ["--config", cfg, "--out", ".", "--quiet"], "current folder")
    else:
        refused(capsys, ["--config", cfg, "--out", str(folder), "--quiet"],
                "not empty", "not written by phantom_ctrl")
    assert contents(folder) == {"thesis.tex": b"precious"}


def test_a_rerun_replaces_an_earlier_batch_exactly(tmp_path, capsys):
    out = tmp_path / "out"
    earlier_output(out, [f"run_{b:03d}.parquet" for b in range(5)])
    batch = {"sim": {"duration": 0.1, "engine": "numpy"},
             "trajectory": {"type": "exciting", "n_runs": 3, "seed": 1}}
    assert main(["--config", write(tmp_path, batch), "--out", str(out), "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([MANIFEST, "config.yaml", "metrics.json",
                            "run_000.parquet", "run_001.parquet", "run_002.parquet"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml", "out"]  # no temp left


def test_a_failed_rerun_leaves_the_earlier_output_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    before = earlier_output(out)
    cfg = write(tmp_path, {"disturbances": [{"type": "joint_torque", "torque": [50, 50, 50]}],
                           "sim": {"duration": 0.5, "engine": "numpy"}})
    refused(capsys, ["--config", cfg, "--out", str(out), "--quiet"], "diverged")
    assert contents(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.yaml", "out"]


def test_atomic_output_cleans_up_on_an_exception_and_keeps_the_earlier_folder(tmp_path):
    out = tmp_path / "out"
    before = earlier_output(out)
    with pytest.raises(KeyboardInterrupt), atomic_output(out) as tmp:
        (tmp / "half.parquet").write_text("partial")
        raise KeyboardInterrupt
    assert contents(out) == before and sorted(os.listdir(tmp_path)) == ["out"]
    with pytest.raises(OutputError, match="is a file"):
        with atomic_output(out / MANIFEST):
            pass


# --- limits -------------------------------------------------------------------------------


@pytest.mark.parametrize("setting, words", [
    ("sim.duration=.inf", ["sim.duration", "finite"]),
    ("sim.duration=1e9", ["control periods", "absurdly long"]),
    ("sim.dt=1e-9", ["control periods", "absurdly long"]),
    ("sim.log_every=1000", ["log_every", "log would be empty"]),
    ("sim.duration=.nan", ["sim.duration", "finite"]),
])
def test_absurd_limits_are_refused_naming_the_number(tmp_path, capsys, monkeypatch, setting,
                                                     words):
    no_work(monkeypatch)
    refused(capsys, ["--config", write(tmp_path, SHORT), "--out", str(tmp_path / "o"),
                     "--quiet", "--set", setting], *words)
    assert not (tmp_path / "o").exists()


def test_a_log_that_would_not_fit_in_memory_is_refused_naming_its_size(monkeypatch):
    import phantom_ctrl.sim.settings as settings
    from phantom_ctrl.errors import ConfigError

    s = settings.SimSettings(duration=1000.0, log_every=1)
    monkeypatch.setattr(settings, "_available_memory", lambda: 2**30)
    need = s.log_bytes(100, 40)
    assert need == (10**6 + 1) * 100 * 40 * 8
    with pytest.raises(ConfigError, match="GiB"):
        s.check_log_memory(100, 40)
    s.check_log_memory(1, 10)  # 80 MB of 1 GiB: fine


def test_q0_outside_the_joint_limits_is_refused_naming_the_joint(tmp_path, capsys, monkeypatch):
    hi = load_phantom().q_upper
    cfg = write(tmp_path, {**SHORT, "robot": {"q0": [0.0, float(hi[1]) + 0.5, 0.0]}})
    refused(capsys, ["--config", cfg, "--out", str(tmp_path / "o"), "--quiet"],
            "robot.q0", "joint 2", "outside its limits")


# --- models -------------------------------------------------------------------------------


def bad_urdf(tmp_path, mass: str) -> str:
    text = PHANTOM_URDF.read_text().replace('<mass value="0.2359"/>', f'<mass value="{mass}"/>')
    assert f'<mass value="{mass}"/>' in text
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("mass", ["0", "-0.2"])
@pytest.mark.parametrize("backend", ["pinocchio", "compiled"])
def test_a_link_without_positive_mass_is_a_model_error(tmp_path, capsys, mass, backend):
    cfg = write(tmp_path, {**SHORT, "robot": {"urdf": bad_urdf(tmp_path, mass),
                                              "backend": backend}})
    refused(capsys, ["--config", cfg, "--out", str(tmp_path / "o"), "--quiet"],
            "robot.urdf", "mass", "not positive")


def test_an_inertia_breaking_the_triangle_inequality_is_a_model_error_when_strict(tmp_path):
    text = PHANTOM_URDF.read_text()
    start = text.index('<mass value="0.2359"/>')
    head, tail = text[:start], text[start:]
    i0, i1 = tail.index("<inertia "), tail.index("/>", tail.index("<inertia ")) + 2
    tail = tail[:i0] + ('<inertia ixx="1e-4" iyy="1e-4" izz="1" ixy="0" ixz="0" iyz="0"/>'
                        ) + tail[i1:]
    (tmp_path / "tri.urdf").write_text(head + tail)
    with pytest.raises(ModelError, match="triangle"):
        load_robot(tmp_path / "tri.urdf", inertia="strict")


ARM = ["torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8))]


@pytest.mark.parametrize("robot, words", [
    ({"joints": ["torso_lift_joint", "arm_9_joint"]},
     ("robot.joints", "'arm_9_joint'", "arm_7_joint, ", "head_2_joint")),
    ({"joints": ["arm_1_joint", "hand_index_virtual_joint"]},
     ("robot.joints", "mimics 'hand_index_joint'")),
    ({"joints": ["arm_1_joint", "arm_1_joint"]}, ("robot.joints", "more than once")),
    ({"joints": []}, ("robot.joints", "at least one")),
    ({"joints": ARM, "locked": {"head_2_joint": 2.0}},
     ("robot.locked", "head_2_joint = 2 rad", "[-1.047, 0.785] rad")),
    ({"joints": ARM[1:], "locked": {"torso_lift_joint": 0.5}},
     ("robot.locked", "torso_lift_joint = 0.5 m", "[0, 0.35] m")),
    ({"joints": ARM, "locked": {"arm_2_joint": 0.0}}, ("robot.locked", "also in robot.joints")),
    ({"joints": ARM, "locked": {"nope": 0.0}}, ("robot.locked", "'nope'", "wheel_left_joint")),
    ({"joints": ARM, "base": {"type": "planar", "pose": [1.0, 2.0]}},
     ("robot.base", "3 values", "m, m, rad")),
    ({"joints": ARM, "base": {"type": "fixed", "pose": [0.0, 0.0, 0.0]}},
     ("robot.base", "no pose")),
    ({"joints": ARM, "inertia": "maybe"}, ("robot.inertia", "strict")),
    ({"joints": ARM, "inertia": "strict"},
     ("robot.urdf", "'arm_1_link'", "0.00191, 0.00846, 0.0106 kg·m²", "triangle")),
    ({"joints": ARM, "q0": [0.1] * 7}, ("robot.q0", "8")),
])
def test_bad_joints_locked_base_or_inertia_are_one_line(tmp_path, capsys,
                                                        mobile_manipulator_urdf, robot, words):
    cfg = write(tmp_path, {**SHORT, "robot": {"urdf": mobile_manipulator_urdf, **robot}})
    refused(capsys, ["--config", cfg, "--out", str(tmp_path / "o"), "--quiet"], *words)


def test_the_phantom_preset_keeps_its_joints(tmp_path, capsys):
    cfg = write(tmp_path, {**SHORT, "robot": {"joints": ["theta1"]}})
    refused(capsys, ["--config", cfg, "--out", str(tmp_path / "o"), "--quiet"],
            "robot.joints", "phantom preset")


def test_nan_or_complex_states_are_non_finite_errors():
    robot = load_phantom("pinocchio")
    with pytest.raises(NonFiniteError, match="q contains NaN"):
        robot.gravity(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(NonFiniteError, match="complex"):
        robot.mass_matrix(np.zeros(3, dtype=complex))


# --- config files -------------------------------------------------------------------------


@pytest.mark.parametrize("content, words", [
    (b"sim: {duration: 0.1}  # \xe9t\xe9\n", ["not UTF-8"]),
    ("sim: {duration: 0.1}\nsim: {dt: 0.002}\n", ["duplicate key 'sim'", "line 2"]),
    ("sim:\n  duration: 0.1\n  duration: 0.2\n", ["duplicate key 'duration'", "line 3"]),
    ("", ["is empty", "{}"]),
    ("# only a comment\n", ["is empty"]),
])
def test_unreadable_configs_are_refused(tmp_path, capsys, content, words):
    refused(capsys, ["--config", write(tmp_path, content), "--out", str(tmp_path / "o"),
                     "--quiet"], *words)


# --- logs ---------------------------------------------------------------------------------


def test_read_log_on_a_foreign_file_names_what_is_missing(tmp_path):
    (tmp_path / "notes.parquet").write_text("not parquet at all")
    with pytest.raises(LogFormatError, match="not a Parquet log"):
        read_log(tmp_path / "notes.parquet")
    pq.write_table(pa.table({"time": [0.0, 1.0], "q_1": [0.0, 0.1]}), tmp_path / "a.parquet")
    with pytest.raises(LogFormatError, match="no 't' column"):
        read_log(tmp_path / "a.parquet")
    pq.write_table(pa.table({"t": [0.0, 1.0], "price": [3.0, 4.0]}), tmp_path / "b.parquet")
    with pytest.raises(LogFormatError, match="'price'"):
        read_log(tmp_path / "b.parquet")
    pq.write_table(pa.table({"t": [0.0, 1.0], "q_1": [0.0, 0.1]}), tmp_path / "c.parquet")
    with pytest.raises(LogFormatError, match="no v_"):
        read_log(tmp_path / "c.parquet")


def test_the_viewer_on_a_foreign_parquet_is_one_line(tmp_path, capsys):
    from phantom_ctrl.commands.viz import main as viz

    pq.write_table(pa.table({"a": [1, 2]}), tmp_path / "x.parquet")
    refused(capsys, ["--log", str(tmp_path / "x.parquet"), "--html", str(tmp_path / "o.html")],
            "not a phantom_ctrl log", cli=viz)
    assert not (tmp_path / "o.html").exists()


# --- sweeps -------------------------------------------------------------------------------


def test_a_sweep_with_failed_runs_exits_1_with_a_summary(tmp_path, capsys):
    from phantom_ctrl.sweep import main as sweep

    spec = {"base": {"sim": {"duration": 0.2, "engine": "numpy"}},
            "list": [{"sim.seed": 0},
                     {"disturbances": [{"type": "joint_torque", "torque": [50, 50, 50]}]}]}
    out = tmp_path / "s"
    assert sweep(["--config", write(tmp_path, spec), "--out", str(out), "--quiet",
                  "--n-jobs", "1"]) == 1
    captured = capsys.readouterr()
    assert "1 ok, 1 failed" in captured.out and "diverged" in captured.out
    one_error_line(captured.err, "1 of 2 runs failed")
    assert (out / MANIFEST).is_file() and len(list((out / "runs").glob("*.json"))) == 2


def test_a_sweep_refuses_a_foreign_folder_and_prunes_stale_records(tmp_path, capsys):
    from phantom_ctrl.sweep import main as sweep

    foreign = tmp_path / "f"
    foreign.mkdir()
    (foreign / "data.csv").write_text("1,2")
    spec = write(tmp_path, {"base": {"sim": {"duration": 0.1, "engine": "numpy"}},
                            "list": [{"sim.seed": 0}]})
    refused(capsys, ["--config", spec, "--out", str(foreign), "--quiet"], "not empty",
            cli=sweep)
    assert contents(foreign) == {"data.csv": b"1,2"}
    out = tmp_path / "s"
    assert sweep(["--config", spec, "--out", str(out), "--quiet", "--n-jobs", "1"]) == 0
    (out / "runs" / "stale_run.json").write_text("{}")
    assert sweep(["--config", spec, "--out", str(out), "--quiet", "--n-jobs", "1"]) == 0
    assert "reused" in capsys.readouterr().out
    assert len(list((out / "runs").glob("*.json"))) == 1
    assert not (out / "runs" / "stale_run.json").exists()
