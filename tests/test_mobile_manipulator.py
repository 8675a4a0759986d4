"""A manufacturer's URDF as it is: a mobile manipulator's torso and arm through every tool.

The synthetic URDF (``tests/urdf_builder.py``) has what a TIAGo's has: wheels, a prismatic
torso, a 7-joint arm, a head, a hand with a mimic joint, and a CAD inertia that breaks the
triangle inequality. With ``robot.joints`` = the torso and the 7 arm joints: a figure-eight
runs from a minimal config (the derived start posture and gains), the warning is one line,
``learn`` replays a ROS 2 bag of the whole robot (matched by name) to the simulator's own
estimate, and identification makes the CAD inertia consistent.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from phantom_ctrl.commands.sim import main
from phantom_ctrl.io.log import read_log
from phantom_ctrl.io.writers import write_bag
from phantom_ctrl.learn import learn_from_logs
from phantom_ctrl.model.identified import load_identified
from phantom_ctrl.model.inertia import check_inertias
from phantom_ctrl.model.loading import load_robot

pytestmark = pytest.mark.filterwarnings("ignore::phantom_ctrl.errors.ModelWarning")

# the rest of the robot, in the bag's messages too (another order): matched by name
OTHERS = {"wheel_left_joint": 0.0, "wheel_right_joint": 0.0, "head_1_joint": 0.0,
          "head_2_joint": 0.0, "hand_index_joint": 0.0, "hand_index_virtual_joint": 0.1}


def _quiet(argv, cli=main):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = cli(argv)
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def run(tmp_path_factory, mobile_manipulator_urdf, urdfs):
    """The CLI on a minimal figure-eight config of the torso and arm (0.4 s, 1 kHz log)."""
    tmp = tmp_path_factory.mktemp("mobile_manipulator_run")
    cfg = {"robot": {"urdf": mobile_manipulator_urdf, "joints": list(urdfs.ARM_JOINTS)},
           "sim": {"duration": 0.4, "log_every": 1}, "estimate": {"model_error": 0.1},
           "observers": ["ndob"], "trajectory": {"type": "figure_eight"}}
    (tmp / "cfg.yaml").write_text(yaml.safe_dump(cfg))
    status, out, err = _quiet(["--config", str(tmp / "cfg.yaml"), "--out", str(tmp / "sim"),
                               "--quiet"])
    assert status == 0, err
    return {"tmp": tmp, "out": tmp / "sim", "stderr": err, "log": read_log(tmp / "sim" /
                                                                             "log.parquet")}


def test_a_figure_eight_runs_on_the_torso_and_arm_with_one_warning_line(run, urdfs):
    lines = run["stderr"].strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: "), run["stderr"]
    assert "'arm_1_link'" in lines[0] and "0.00191, 0.00846, 0.0106 kg·m²" in lines[0]
    resolved = yaml.safe_load((run["out"] / "config.yaml").read_text())["robot"]
    assert resolved["joints"] == list(urdfs.ARM_JOINTS) and resolved["inertia"] == "warn"
    assert resolved["base"] == {"type": "fixed", "pose": None}
    metrics = json.loads((run["out"] / "metrics.json").read_text())
    assert metrics["warnings"] == [lines[0].removeprefix("warning: ")]
    log = run["log"]
    assert log["q"].shape[1:] == (1, 8) and log.metadata["engine"] == "compiled"
    # it tracks: the end effector stays within 1 mm of the 20 mm figure-eight [m]
    error = np.linalg.norm(log["x"][:, 0] - log["x_des"][:, 0], axis=1)
    travel = np.ptp(log["x_des"][:, 0], axis=0).max()
    assert error.max() < 1e-3 and travel > 5e-3
    torso = log["q"][:, 0, 0]
    assert 0.0 <= torso.min() and torso.max() <= 0.35  # the lift stays in its range [m]


@pytest.fixture(scope="module")
def bag(run, urdfs):
    """The run as a ROS 2 bag of the whole robot, and a learn config of the same robot."""
    log, tmp = run["log"], run["tmp"]
    path = write_bag(tmp / "bag", np.asarray(log.t), log["q"][:, 0], log["v"][:, 0],
                     log["tau_cmd"][:, 0], list(urdfs.ARM_JOINTS), order=list(range(8))[::-1],
                     extra=OTHERS)
    resolved = yaml.safe_load((run["out"] / "config.yaml").read_text())
    assert "name" not in resolved["robot"]  # a URDF robot's resolved section names no preset
    # the observer as the simulation had it, its gain derived (Y = ω_b M̂(q0)) by learn too
    cfg = {"robot": resolved["robot"], "estimate": resolved["estimate"], "model": None,
           "observers": ["ndob"], "skip_s": 0.05, "min_segment_s": 0.2}
    return path, cfg


def test_learn_replays_a_bag_of_the_whole_robot_to_the_online_estimate(run, bag, urdfs):
    log, tmp = run["log"], run["tmp"]
    names = list(urdfs.ARM_JOINTS)
    path, cfg = bag
    result = learn_from_logs(cfg, [path], out=tmp / "learn")
    (segment,) = result.segments
    online = log["tau_hat_ndob"][:, 0]
    assert np.abs(online).max() > 1.0  # N·m (N on the torso): a real estimate
    np.testing.assert_allclose(segment.replay.tau_hat["ndob"], online, rtol=0, atol=1e-9)
    assert result.metrics["robot_warnings"] and "arm_1_link" in result.metrics[
        "robot_warnings"][0]
    described = yaml.safe_load((tmp / "learn" / "estimator.yaml").read_text())["robot"]
    assert described["joints"] == names  # the estimator loads the same 8 joints


def test_identified_from_the_bag_the_cad_inertia_is_made_consistent(run, bag, urdfs):
    path, cfg = bag
    ndob = {"name": "ndob", "params": {"method": "implicit"}}
    identify = dict(cfg, identify={"decimate": 10}, observers=[ndob])
    learned = learn_from_logs(identify, [path], out=run["tmp"] / "identified")
    assert learned.metrics["identification"]["physically_consistent"]
    robot = load_robot(cfg["robot"]["urdf"], joints=urdfs.ARM_JOINTS)
    identified = load_identified(run["tmp"] / "identified" / "identified.yaml", robot)
    check_inertias(identified.pin_model, "the identified model")  # arm_1_link included


def test_identification_takes_a_robot_section(tmp_path, mobile_manipulator_urdf):
    from identification.__main__ import main as identify

    cfg = {"robot": {"urdf": mobile_manipulator_urdf, "joints": ["arm_1_joint", "arm_8_joint"]}}
    (tmp_path / "id.yaml").write_text(yaml.safe_dump(cfg))
    status, _, err = _quiet(["--config", str(tmp_path / "id.yaml"), "--out",
                             str(tmp_path / "o")], identify)
    lines = err.strip().splitlines()
    assert status == 2 and len(lines) == 1 and "robot.joints: no joint 'arm_8_joint'" in lines[0]
    assert not Path(tmp_path / "o").exists()
