"""Link surfaces from a robot's collision geometry: seeded surface points and their Jacobians.

The URDF's ``<collision>`` meshes (and boxes) are read with Pinocchio's geometry loader; each
geometry is attached to a frame, and its triangles are expressed in that frame's axes. A link
(1-based, the last actuated joint that moves the frame) owns every geometry on its frames, so
the Panda's link 7 is the flange, the hand and the fingers.

:func:`sample_surface` draws points uniformly on a link's surface (area-weighted triangles,
uniform barycentric coordinates) with their outward normals, from a seed.
:func:`surface_jacobians` gives the position Jacobians of many such points at one
configuration in one pass (J_frame + the lever arm), as
:func:`~phantom_ctrl.disturbances.collisions.site_jacobian` does for one site.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.errors import ConfigError, ModelError

__all__ = ["LinkMesh", "SurfacePoints", "link_meshes", "sample_surface", "surface_jacobians",
           "frame_link"]


@dataclass(frozen=True)
class LinkMesh:
    """Triangles of one geometry: vertices (m, 3) [m] in ``frame``'s axes, faces (t, 3)."""

    frame: str
    link: int
    vertices: np.ndarray
    faces: np.ndarray


@dataclass(frozen=True)
class SurfacePoints:
    """Points on link surfaces.

    Per point: its frame, offset [m] and outward unit normal (frame axes), its 1-based link.
    """

    frames: tuple[str, ...]
    offsets: np.ndarray
    normals: np.ndarray
    links: np.ndarray

    def __len__(self) -> int:
        return len(self.frames)

    def select(self, idx: np.ndarray) -> SurfacePoints:
        """The points at the indices (or boolean mask) idx."""
        idx = np.arange(len(self))[np.asarray(idx)]
        return SurfacePoints(tuple(self.frames[i] for i in idx), self.offsets[idx],
                             self.normals[idx], self.links[idx])


def frame_link(robot: Any, frame: str) -> int:
    """The 1-based link of a frame: the last actuated coordinate that moves it (0: none)."""
    m = robot.pin_model
    j = m.frames[m.getFrameId(frame)].parentJoint
    rows = [m.joints[s].idx_v for s in m.supports[j] if s > 0 and m.joints[s].nv == 1]
    if not rows:
        return 0
    moving = np.nonzero(np.abs(np.asarray(robot.G)[rows]).max(axis=0) > 0)[0]
    return int(moving[-1]) + 1 if moving.size else 0


_BOX_FACES = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                       [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])


def _triangles(geom: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    kind = type(geom).__name__
    if kind.startswith("BVHModel"):
        V = np.asarray(geom.vertices(), dtype=float)
        T = np.array([[t[0], t[1], t[2]] for t in (geom.tri_indices(i)
                                                     for i in range(geom.num_tris))], dtype=int)
        return V, T
    if kind == "Box":
        h = np.asarray(geom.halfSide, dtype=float)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return corners * h, _BOX_FACES
    raise ModelError(f"collision geometry {name!r}: shape {kind} is not supported (meshes and "
                     "boxes are)")


def link_meshes(robot: Any) -> list[LinkMesh]:
    """The collision triangles of every moving link of ``robot`` (from its URDF).

    Raises:
        ModelError: If the robot has no URDF or no collision geometry on a moving link.
    """
    import pinocchio as pin

    cached = getattr(robot, "_link_meshes", None)
    if cached is not None:
        return list(cached)
    path = getattr(robot, "urdf_path", None)
    if path is None or not Path(path).is_file():
        raise ModelError(f"robot {getattr(robot, 'name', '?')!r} has no URDF file: no collision "
                         "geometry for contact-point isolation")
    p = Path(path).resolve()
    m = robot.pin_model
    try:
        gm = pin.buildGeomFromUrdf(m, str(p), pin.COLLISION,
                                   package_dirs=[str(a) for a in p.parents])
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"cannot read the collision geometry of {p}: {exc}") from None
    out = []
    for g in gm.geometryObjects:
        frame = m.frames[g.parentFrame].name
        link = frame_link(robot, frame)
        if link == 0:
            continue
        V, T = _triangles(g.geometry, g.name)
        # geometry placement is relative to the parent joint; express it in the frame's axes
        M = m.frames[g.parentFrame].placement.inverse() * g.placement
        out.append(LinkMesh(frame, link, V @ M.rotation.T + M.translation, T))
    if not out:
        raise ModelError(f"robot {getattr(robot, 'name', '?')!r} ({p.name}) has no collision "
                         "geometry on its moving links: contact-point isolation needs link "
                         "surfaces")
    try:
        robot._link_meshes = tuple(out)
    except AttributeError:
        pass
    return out


def _face_normals(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals and areas [m²] of the triangles.

    Normals by the winding, all flipped if most of the area faces the mesh's centre.
    """
    a, b, c = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    cr = np.cross(b - a, c - a)
    area = 0.5 * np.linalg.norm(cr, axis=1)
    n = cr / np.maximum(2 * area, 1e-300)[:, None]
    centre = (a + b + c) / 3.0
    outward = np.einsum("ij,ij->i", n, centre - V.mean(axis=0))
    if np.sum(area * np.sign(outward)) < 0:  # the mesh is wound inwards
        n = -n
    return n, area


def sample_surface(robot: Any, per_link: int, seed: int, links: list[int] | None = None,
                   min_axis_distance: float = 0.0) -> SurfacePoints:
    """``per_link`` points uniformly on each link's collision surface, from ``seed``.

    Args:
        robot: The robot model (with a URDF carrying collision geometry).
        per_link: Points per link (≥ 1).
        seed: Seed of the draw (the same seed gives the same points).
        links: The 1-based links to sample (default: every moving link with geometry).
        min_axis_distance: Reject points closer than this [m] to their own joint's axis
            (where a force gives that joint little torque).

    Raises:
        ModelError: No collision geometry, or none on a requested link.
        ConfigError: On per_link < 1, a negative distance, or if the rejection leaves too few
            points on a link.
    """
    if per_link < 1 or min_axis_distance < 0:
        raise ConfigError(f"surface sampling: need per_link >= 1 and min_axis_distance >= 0 "
                          f"[m], got {per_link}, {min_axis_distance}")
    meshes = link_meshes(robot)
    have = sorted({lm.link for lm in meshes})
    want = have if links is None else sorted(set(int(k) for k in links))
    missing = [k for k in want if k not in have]
    if missing:
        raise ModelError(f"no collision geometry on link(s) {missing}; links with geometry: "
                         f"{have}")
    rng = np.random.default_rng(seed)
    q0 = np.clip(np.zeros(robot.nv), robot.q_lower, robot.q_upper)
    frames: list[str] = []
    offsets, normals, out_links = [], [], []
    for k in want:
        parts = [lm for lm in meshes if lm.link == k]
        tri, nrm, area, owner = [], [], [], []
        for i, lm in enumerate(parts):
            n, a = _face_normals(lm.vertices, lm.faces)
            tri.append(lm.vertices[lm.faces])
            nrm.append(n)
            area.append(a)
            owner.append(np.full(len(a), i))
        Tr, N, A, own = (np.concatenate(x) for x in (tri, nrm, area, owner))
        got_p: list[np.ndarray] = []
        got_n: list[np.ndarray] = []
        got_f: list[str] = []
        for _ in range(50):  # rejection rounds
            need = per_link - len(got_f)
            if need <= 0:
                break
            m = 4 * need
            f = rng.choice(len(A), size=m, p=A / A.sum())
            u, v = rng.random(m), rng.random(m)
            flip = u + v > 1
            u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
            P = Tr[f, 0] + u[:, None] * (Tr[f, 1] - Tr[f, 0]) + v[:, None] * (Tr[f, 2] - Tr[f, 0])
            keep = np.ones(m, bool)
            if min_axis_distance > 0:
                pts = SurfacePoints(tuple(parts[o].frame for o in own[f]), P, N[f],
                                    np.full(m, k))
                lever = np.linalg.norm(surface_jacobians(robot, q0, pts)[0][:, :, k - 1], axis=1)
                keep = lever >= min_axis_distance
            idx = np.nonzero(keep)[0][:need]
            got_p += list(P[idx])
            got_n += list(N[f[idx]])
            got_f += [parts[own[f[i]]].frame for i in idx]
        if len(got_f) < per_link:
            raise ConfigError(f"link {k}: fewer than {per_link} surface points at least "
                              f"{min_axis_distance} m from its joint axis")
        frames += got_f
        offsets += got_p
        normals += got_n
        out_links += [k] * per_link
    return SurfacePoints(tuple(frames), np.array(offsets), np.array(normals),
                         np.array(out_links, dtype=int))


def surface_jacobians(robot: Any, q: np.ndarray, pts: SurfacePoints
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Position Jacobians (P, 3, n) [m/rad] and outward normals (P, 3), in task axes, at q (n,).

    A force F (task axes) at point p acts on the joints as τ = J_pᵀ F.
    """
    import pinocchio as pin

    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (robot.nv,):
        raise ConfigError(f"q must have {robot.nv} values, got shape {q.shape}")
    m = robot.pin_model
    d = pin.Data(m)
    qc = robot._map.config(q[None])[0]
    pin.forwardKinematics(m, d, qc)
    R_task = robot.task_pose[0]
    G = np.asarray(robot.G)
    J = np.zeros((len(pts), 3, robot.nv))
    N = np.zeros((len(pts), 3))
    frames = np.array(pts.frames)
    for name in dict.fromkeys(pts.frames):
        sel = np.nonzero(frames == name)[0]
        fid = m.getFrameId(name)
        Jf = pin.computeFrameJacobian(m, d, qc, fid, pin.LOCAL_WORLD_ALIGNED)
        R = d.oMf[fid].rotation
        Jv, Jw = R_task.T @ (Jf[:3] @ G), R_task.T @ (Jf[3:] @ G)
        r = pts.offsets[sel] @ (R_task.T @ R).T  # lever arms, task axes (k, 3)
        J[sel] = Jv[None] - np.cross(r[:, :, None], Jw[None], axis=1)
        N[sel] = pts.normals[sel] @ (R_task.T @ R).T
    return J, N
