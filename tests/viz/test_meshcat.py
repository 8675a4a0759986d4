"""Replay of a RunLog in Meshcat: frames, kinematics, what a viewer sees, atomic HTML."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from meshcat import transformations as tf

from phantom_ctrl.errors import PhantomCtrlError, ShapeError
from phantom_ctrl.io.log import RunLog
from phantom_ctrl.viz.meshcat import (
    DESIRED_POINT,
    EE_POINT,
    FORCE_MARKER,
    FORCE_PATH,
    OBSTACLE_PATH,
    PATH_ACTUAL,
    PATH_DESIRED,
    Panel,
    frame_panels,
    replay,
    write_comparison,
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
def test_animated_robot_and_ee_marker_follow_the_log(runs, name):
    """Every drawn visual is where Pinocchio puts it; the ee marker rides on the log's x."""
    _, rep, log, robot = _record(runs, name, downsample=2)
    model, data = robot.pin_model, robot.pin_model.createData()
    package_dirs = [str(p) for p in Path(robot.urdf_path).resolve().parents]
    visuals = pin.buildGeomFromUrdf(
        model, robot.urdf_path, pin.GeometryType.VISUAL, package_dirs=package_dirs
    )
    gdata = visuals.createData()
    clips = _clips(rep)
    k = len(rep.t) - 1
    pin.forwardKinematics(model, data, rep.q_tree[k])
    pin.updateGeometryPlacements(model, data, visuals, gdata)
    names = [o.name for o in visuals.geometryObjects]
    for node in rep.visual_nodes:
        tracks = clips[node]
        T = _pose(tracks[".position"][k]["value"], tracks[".quaternion"][k]["value"])
        np.testing.assert_allclose(T, gdata.oMg[names.index(node.split("/")[-1])].homogeneous,
                                   atol=1e-6)
    ee = np.array([key["value"] for key in clips[EE_POINT][".position"]])
    np.testing.assert_allclose(ee, _to_world(robot, log["x"][::2, 0]), atol=1e-9)


def _scaled_force(log, peak_N):
    """The log with F_contact rescaled so that its largest |F| is ``peak_N`` [N]."""
    F = np.asarray(log["F_contact"])
    F = F * (peak_N / np.linalg.norm(F, axis=2).max())
    return RunLog(np.array(log.t), dict(log.signals, F_contact=F), dict(log.metadata))


def _camera(recorder):
    """(target, position) of the default camera in the scene's frame (the world) [m]."""
    # the orbit controls look at the origin: the scene is shifted to put the target there
    target = -np.asarray(recorder.transform("/meshcat")["matrix"]).reshape(4, 4).T[:3, 3]
    props = {p["property"]: p["value"] for p in recorder.properties(
        "/Cameras/default/rotated/<object>")}
    a, b, c = props["position"]  # Meshcat's y-up frame: world = (a, -c, b)
    return target, target + np.array([a, -c, b]), props


@pytest.mark.parametrize("name", ["phantom", "ur5"])
def test_scene_has_obstacle_paths_marker_and_arrow(runs, name):
    recorder, rep, log, robot = _record(runs, name)
    paths = recorder.object_paths
    for node in (f"{OBSTACLE_PATH}/0", PATH_DESIRED, PATH_ACTUAL, DESIRED_POINT, EE_POINT,
                 f"{FORCE_PATH}/shaft", f"{FORCE_PATH}/head", FORCE_MARKER):
        assert f"/meshcat/{node}" in paths, node
    desired = recorder.object(f"/meshcat/{PATH_DESIRED}")["object"]["geometries"][0]
    packed = desired["data"]["attributes"]["position"]["array"]  # msgpack Float32Array ext
    vertices = np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3)
    path = _to_world(robot, log["x_des"][:, 0])
    gap = np.linalg.norm(vertices[:, None, :] - path[None, ::5, :], axis=2).min(axis=1)
    # a tube: every vertex about one radius from the path, thick enough to see (> 0.5 % view)
    radius = 0.8 * rep.view.tube_radius
    assert gap.max() < 1.5 * radius + np.linalg.norm(np.diff(path[::5], axis=0), axis=1).max()
    assert 2 * radius > 0.005 * rep.view.view_height  # > 4 px of an 800 px view
    for k in (0, len(rep.t) - 1):  # the desired-point marker rides on x_des
        T = _pose(_clips(rep)[DESIRED_POINT][".position"][k]["value"], [0, 0, 0, 1])
        np.testing.assert_allclose(T[:3, 3], path[k], atol=1e-9)


@pytest.mark.parametrize("name", ["phantom", "ur5"])
def test_motion_framing_is_a_close_up_and_hides_the_origin_grid(runs, name):
    recorder, rep, log, robot = _record(runs, name, frame="motion")
    points = np.vstack([_to_world(robot, log[k][:, 0]) for k in ("x", "x_des")])
    extent = np.ptp(points, axis=0).max()
    target, eye, props = _camera(recorder)
    assert np.all(target >= points.min(axis=0) - 1e-9) and np.all(target <= points.max(axis=0))
    distance = np.linalg.norm(eye - target)
    assert 1.0 < distance / max(extent, 0.01) < 6.0  # close: the path fills the view
    view_height = 2 * distance * np.tan(np.radians(props["fov"]) / 2)
    assert 0.3 < max(extent, 0.01) / view_height < 0.9
    model, data = robot.pin_model, robot.pin_model.createData()
    pin.forwardKinematics(model, data, rep.q_tree[0])
    last = model.frames[model.getFrameId(robot.ee_frame)].parentJoint
    tool = points[0] - data.oMi[last].translation  # from the joint carrying the ee, outward
    off_arm = points[0] - data.oMi[1].translation
    side = (eye - target) @ (off_arm / np.linalg.norm(off_arm) + 2 * tool / np.linalg.norm(tool))
    if name == "phantom":  # the eight's plane, seen from off the arm's side, not the links'
        assert side > 0
    for node in ("/Grid", "/Axes"):
        prop = recorder.properties(node)[0]
        assert (prop["property"], prop["value"]) == ("visible", False)


@pytest.mark.parametrize("frame, share", [("motion", 0.15), ("arm", 0.05)])
@pytest.mark.parametrize("peak_N", [0.2, 130.0])
def test_arrow_length_is_a_fraction_of_the_view_for_any_force(runs, peak_N, frame, share):
    log, robot, obstacle = runs["phantom"]
    recorder = SceneRecorder()
    rep = replay(recorder.visualizer(), _scaled_force(log, peak_N), robot, obstacle,
                 frame=frame)
    longest = rep.arrow_length.max()
    assert share < longest / rep.view.view_height < 0.6, longest
    assert rep.force_N.max() == pytest.approx(peak_N)
    assert longest > 20 * rep.view.tube_radius  # reads as an arrow beside the drawn paths


def test_force_arrow_length_and_direction_follow_F_contact(runs):
    scale = 0.05
    _, rep, log, robot = _record(runs, "phantom", force_scale=scale)
    tracks = _clips(rep)[FORCE_PATH]
    F_world = _to_world(robot, log["F_contact"][:, 0]) - _to_world(robot, np.zeros(3))
    norm = np.linalg.norm(F_world, axis=1)
    assert (norm > 0).any() and (norm == 0).any()
    np.testing.assert_allclose(rep.arrow_length, scale * norm, rtol=1e-12)
    np.testing.assert_allclose(rep.force_N, norm, rtol=1e-12)
    shaft = np.array([k["value"][1] for k in _clips(rep)[f"{FORCE_PATH}/shaft"][".scale"]])
    head = np.array([k["value"][1] for k in _clips(rep)[f"{FORCE_PATH}/head"][".scale"]])
    assert np.all(shaft <= scale * norm + 1e-6) and np.all(head <= 1.0)
    x_world = _to_world(robot, log["x"][:, 0])
    for k in np.flatnonzero(norm > 0):
        T = _pose(tracks[".position"][k]["value"], tracks[".quaternion"][k]["value"])
        u = F_world[k] / norm[k]
        np.testing.assert_allclose(T[:3, 1], u, atol=1e-9)  # y along F
        # starts on the surface of the end-effector marker
        np.testing.assert_allclose(T[:3, 3], x_world[k] + rep.view.marker_radius * u,
                                   atol=1e-9)


def test_halfspace_volume_lies_on_the_obstacle_side_of_the_boundary(runs):
    recorder, rep, log, robot = _record(runs, "phantom")
    _, _, halfspace = runs["phantom"]
    T = np.asarray(recorder.transform(f"/meshcat/{OBSTACLE_PATH}/0")["matrix"]).reshape(4, 4).T
    box = recorder.object(f"/meshcat/{OBSTACLE_PATH}/0")["object"]
    size = np.array([box["geometries"][0][k] for k in ("width", "height", "depth")])
    R, _ = robot.task_pose
    n_world = R @ halfspace.normal  # the free side's normal
    np.testing.assert_allclose(T[:3, 2], n_world, atol=1e-12)  # depth along n
    face = T[:3, 3] + 0.5 * size[2] * n_world  # the face on the free side
    assert (face - _to_world(robot, halfspace.point)) @ n_world == pytest.approx(0, abs=1e-12)
    assert (T[:3, 3] - face) @ n_world < 0  # the volume is inside the obstacle
    assert size[:2] == pytest.approx([1.5 * rep.view.extent] * 2)  # sized to the motion
    assert box["materials"][0]["transparent"] and box["materials"][0]["opacity"] < 1
    assert f"/meshcat/{OBSTACLE_PATH}/0/boundary" in recorder.object_paths


def test_comparison_page_shares_camera_and_force_scale(runs, tmp_path):
    log, robot, obstacle = runs["phantom"]
    weak = _scaled_force(log, 0.2)
    panels = [Panel("NDOB", log, robot, obstacle), Panel("fNN", weak, robot, obstacle)]
    view = frame_panels(panels)
    strong = np.linalg.norm(log["F_contact"][:, 0], axis=1).max()
    assert view.force_scale == pytest.approx(0.5 * view.size / strong)  # the larger |F|
    out = write_comparison(panels, tmp_path / "cmp.html", at_time=0.3)
    text = out.read_text(encoding="utf-8")
    assert text.count('class="pane"') == 2 and "NDOB" in text and "fNN" in text
    assert f"{1e3 * view.force_scale:.3g} mm/N" in text  # the scale, printed, same in both
    assert text.count(f"{1e3 * view.force_scale:.3g} mm/N") == 2
    assert "atTime = hash ? parseFloat(hash[1]) : 0.3" in text
    with pytest.raises(ShapeError, match="force_scale"):
        frame_panels(panels, force_scale=-1.0)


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


def test_a_force_below_the_arrow_scale_gets_a_marker_and_a_label(runs, tmp_path):
    """At a shared scale made for a 36× larger force the weak run's arrow is shorter than
    its head: a marker is shown beside the end effector and its value is labelled."""
    log, robot, obstacle = runs["phantom"]
    strong = np.linalg.norm(log["F_contact"][:, 0], axis=1).max()
    weak = _scaled_force(log, strong / 36)
    view = frame_panels([Panel("NDOB", log, robot, obstacle), Panel("fNN", weak, robot,
                                                                     obstacle)])
    recorder = SceneRecorder()
    rep = replay(recorder.visualizer(), weak, robot, obstacle, view=view)
    F = rep.force_N
    assert (F > 0).any() and (F == 0).any()
    np.testing.assert_array_equal(rep.force_small, F > 0)  # all of the weak run's contact
    marker = np.array([k["value"][0] for k in _clips(rep)[FORCE_MARKER][".scale"]])
    np.testing.assert_array_equal(marker == 1.0, F > 0)  # shown exactly then
    assert (marker[F == 0] < 1e-5).all()
    sphere = recorder.object(f"/meshcat/{FORCE_MARKER}")["object"]["geometries"][0]
    assert sphere["radius"] > 0.003 * rep.view.view_height  # a few pixels at least
    assert (rep.label_at[F > 0] > 0).all()  # the label sits beyond the marker
    page = write_comparison([Panel("fNN", weak, robot, obstacle)], tmp_path / "w.html",
                            force_scale=view.force_scale).read_text(encoding="utf-8")
    assert 'id="flabel0"' in page and "below the arrow scale" in page  # label and legend


def test_ee_marker_replaces_the_urdf_sphere_and_the_robot_is_neutral(runs):
    """The PHANToM's 12 mm ball would hide a 3 mm penetration: a translucent marker sized to
    the motion replaces it; every link is drawn in the neutral robot colour."""
    from phantom_ctrl.viz.scene import COLORS

    recorder, rep, log, robot = _record(runs, "phantom", frame="motion")
    ball = recorder.object(f"/meshcat/{EE_POINT}")["object"]
    assert ball["geometries"][0]["radius"] < 0.002  # [m], the URDF's is 6 mm
    assert ball["geometries"][0]["radius"] == pytest.approx(rep.view.marker_radius)
    assert ball["materials"][0]["transparent"] and ball["materials"][0]["opacity"] < 1
    shapes = [p for p in recorder.object_paths if p.startswith("/meshcat/robot/")]
    assert shapes and not any(p.startswith("/meshcat/robot/ee") for p in shapes)
    for path in shapes:
        assert recorder.object(path)["object"]["materials"][0]["color"] == COLORS["robot"], path
