"""Replay of a RunLog in Meshcat: frames, kinematics, scene objects, atomic HTML."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from meshcat import transformations as tf

from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.viz.meshcat import (
    FORCE_PATH,
    OBSTACLE_PATH,
    PATH_ACTUAL,
    PATH_DESIRED,
    replay,
    write_html,
)
from phantom_ctrl.viz.recorder import SceneRecorder


def _record(runs, name, **kwargs):
    log, robot, obstacle = runs[name]
    recorder = SceneRecorder()
    rep = replay(recorder.visualizer(), log, robot, obstacle, **kwargs)
    return recorder, rep, log, robot


def _clips(rep):
    """Meshcat path → {track name: keys} of the lowered animation."""
    return {
        "/".join(c["path"].split("/")[2:]): {t["name"]: t["keys"] for t in c["clip"]["tracks"]}
        for c in rep.animation.lower()
    }


def _pose(position, quaternion_xyzw):
    x, y, z, w = quaternion_xyzw
    T = tf.quaternion_matrix([w, x, y, z])
    T[:3, 3] = position
    return T


def _to_world(robot, X):
    R, p = robot.task_pose
    return np.asarray(X) @ R.T + p


@pytest.mark.parametrize("name", ["phantom", "ur5"])
@pytest.mark.parametrize("downsample", [1, 3])
def test_one_frame_per_kept_row(runs, name, downsample):
    recorder, rep, log, _ = _record(runs, name, downsample=downsample)
    K = -(-log.t.size // downsample)
    assert rep.t.shape == (K,) and rep.q_tree.shape[0] == K
    np.testing.assert_allclose(rep.t, log.t[::downsample])
    dt = np.median(np.diff(log.t))
    assert rep.fps == pytest.approx(1.0 / (dt * downsample))
    clips = _clips(rep)
    assert set(rep.visual_nodes) <= set(clips)
    for tracks in clips.values():
        for keys in tracks.values():
            assert [k["time"] for k in keys] == list(range(K))
    assert len(recorder.animations) == 1


@pytest.mark.parametrize("name", ["phantom", "ur5"])
def test_animated_robot_reaches_logged_ee_position(runs, name):
    """ee of the animated visual placements = task pose applied to the log's x."""
    _, rep, log, robot = _record(runs, name, downsample=2)
    model, data = robot.pin_model, robot.pin_model.createData()
    fid = model.getFrameId(robot.ee_frame)
    ee_joint = model.frames[fid].parentJoint
    package_dirs = [str(p) for p in Path(robot.urdf_path).resolve().parents]
    visuals = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.VISUAL, package_dirs=package_dirs
    )
    i = next(k for k, o in enumerate(visuals.geometryObjects) if o.parentJoint == ee_joint)
    # ee in the frame of visual i: constant, since both ride on the same joint.
    gdata = visuals.createData()
    pin.framesForwardKinematics(model, data, rep.q_tree[0])
    pin.updateGeometryPlacements(model, data, visuals, gdata)
    ee_in_visual = gdata.oMg[i].inverse() * data.oMf[fid]
    tracks = _clips(rep)[rep.visual_nodes[i]]
    positions, quats = tracks[".position"], tracks[".quaternion"]
    ee_world = np.array(
        [
            (_pose(pk["value"], qk["value"]) @ ee_in_visual.homogeneous)[:3, 3]
            for pk, qk in zip(positions, quats, strict=True)
        ]
    )
    np.testing.assert_allclose(ee_world, _to_world(robot, log["x"][::2, 0]), atol=1e-6)


@pytest.mark.parametrize("name", ["phantom", "ur5"])
def test_scene_has_obstacle_paths_and_arrow(runs, name):
    recorder, _, log, robot = _record(runs, name)
    paths = recorder.object_paths
    for node in (f"{OBSTACLE_PATH}/0", PATH_DESIRED, PATH_ACTUAL, FORCE_PATH):
        assert f"/meshcat/{node}" in paths
    desired = recorder.object(f"/meshcat/{PATH_DESIRED}")["object"]["geometries"][0]
    packed = desired["data"]["attributes"]["position"]["array"]  # msgpack Float32Array ext
    points = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(points, _to_world(robot, log["x_des"][:, 0]), atol=1e-6)  # float32


def test_halfspace_slab_lies_on_the_obstacle_side_of_the_plane(runs):
    recorder, _, _, robot = _record(runs, "phantom", halfspace_size=0.2)
    _, _, halfspace = runs["phantom"]
    T = np.asarray(recorder.transform(f"/meshcat/{OBSTACLE_PATH}/0")["matrix"]).reshape(4, 4).T
    box = recorder.object(f"/meshcat/{OBSTACLE_PATH}/0")["object"]
    size = [box["geometries"][0][k] for k in ("width", "height", "depth")]
    assert size == pytest.approx([0.2, 0.2, 0.2 / 50])
    R, _ = robot.task_pose
    n_world = R @ halfspace.normal
    np.testing.assert_allclose(T[:3, 2], n_world, atol=1e-12)  # slab's thin axis along n
    face = T[:3, 3] + 0.5 * size[2] * n_world  # the face on the free side
    assert (face - _to_world(robot, halfspace.point)) @ n_world == pytest.approx(0, abs=1e-12)
    assert box["materials"][0]["transparent"] and box["materials"][0]["opacity"] < 1


def test_force_arrow_length_and_direction_follow_F_contact(runs):
    scale = 0.05
    _, rep, log, robot = _record(runs, "phantom", force_scale=scale)
    tracks = _clips(rep)[FORCE_PATH]
    lengths = np.array([k["value"][1] for k in tracks[".scale"]])
    F_world = _to_world(robot, log["F_contact"][:, 0]) - _to_world(robot, np.zeros(3))
    norm = np.linalg.norm(F_world, axis=1)
    assert (norm > 0).any() and (norm == 0).any()
    np.testing.assert_allclose(lengths, np.maximum(scale * norm, 1e-6), rtol=1e-12)
    x_world = _to_world(robot, log["x"][:, 0])
    for k in np.flatnonzero(norm > 0):
        T = _pose(tracks[".position"][k]["value"], tracks[".quaternion"][k]["value"])
        np.testing.assert_allclose(T[:3, 1], F_world[k] / norm[k], atol=1e-9)  # y along F
        tail = T[:3, 3] - 0.5 * lengths[k] * T[:3, 1]
        np.testing.assert_allclose(tail, x_world[k], atol=1e-9)  # starts at the ee


def test_bad_arguments_raise(runs):
    log, robot, _ = runs["phantom"]
    vis = SceneRecorder().visualizer()
    with pytest.raises(ShapeError, match="downsample"):
        replay(vis, log, robot, downsample=0)
    with pytest.raises(ShapeError, match="run b=1"):
        replay(vis, log, robot, b=1)
    with pytest.raises(ShapeError, match="coordinates"):
        replay(vis, log, runs["ur5"][1])
    with pytest.raises(PhantomCtrlError, match="obstacle"):
        replay(vis, log, robot, obstacle=["not a fixture"])


def test_write_html_is_atomic_and_self_contained(runs, tmp_path):
    log, robot, obstacle = runs["phantom"]
    out = write_html(log, robot, tmp_path / "replay.html", obstacle, downsample=5)
    text = out.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert "<script src" not in text and "<link" not in text  # nothing fetched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]
    with pytest.raises(ShapeError):
        write_html(log, robot, tmp_path / "bad.html", obstacle, downsample=0)
    with pytest.raises(PhantomCtrlError, match="output folder"):
        write_html(log, robot, tmp_path / "missing" / "x.html")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]
