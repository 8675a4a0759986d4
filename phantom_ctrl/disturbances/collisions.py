"""Short collision-like contacts at any link: seeded half-sine / trapezoid force pulses.

A contact acts at a *site*, a point fixed to a link (a frame's origin plus an offset in that
frame's axes), with a force F(t) = P·s((t − t0)/T)·u along a unit direction u, of peak P [N]
and duration T [s]. It acts on the joints as τ = J_site(q)ᵀ F. A site without a surface normal
takes u in task-frame axes, uniform on the sphere; a site on a link surface (with its outward
normal n, frame axes) takes u in its frame's axes, a push into the surface: uniform within a
cone of half-angle ``push_cone_deg`` about −n (a friction cone; 90° is the half-space
u·n ≤ 0), so the force turns with the link.

``lowering`` says where J_site is evaluated: ``"exact"`` (default) at the true configuration,
which only the NumPy engine can do; ``"reference"`` on the joint-space reference, which the
compiled loop runs as a precomputed joint-torque profile. The reference form is an
approximation (the true q differs by the tracking error); :func:`lowering_error` measures it
on a log.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from phantom_ctrl.components import DISTURBANCES, Strict, Vec3
from phantom_ctrl.disturbances.base import Effect, Lowered, LoweringContext
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.terms import DynamicsTerms

__all__ = ["ContactSite", "Contact", "Collisions", "CollisionsCfg", "SiteCfg", "pulse",
           "site_jacobian", "site_link", "lowering_error", "push_direction"]

Shape = Literal["half_sine", "trapezoid"]
Lowering = Literal["exact", "reference"]


@dataclass(frozen=True)
class ContactSite:
    """A point fixed to a link: frame origin + ``offset`` [m] in the frame's axes.

    ``normal``: the outward unit surface normal there (frame axes), if the site is on a
    surface; the contact direction is then in the frame's axes.
    """

    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    normal: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Contact:
    """One contact: start t0 [s], duration [s], site index, direction (3,), peak [N], shape."""

    t0: float
    duration: float
    site: int
    direction: tuple[float, float, float]
    peak_N: float
    shape: Shape


def pulse(s: np.ndarray, shape: Shape) -> np.ndarray:
    """Unit pulse on s = (t − t0)/T ∈ [0, 1]: a half sine, or a trapezoid (¼ ramps); 0 outside."""
    inside = (s >= 0.0) & (s <= 1.0)
    if shape == "half_sine":
        y = np.sin(np.pi * np.clip(s, 0.0, 1.0))
    else:
        y = np.clip(np.minimum(s, 1.0 - s) / 0.25, 0.0, 1.0)
    return np.where(inside, y, 0.0)


def site_jacobian(robot: Any, q: np.ndarray, site: ContactSite,
                  axes: Literal["task", "frame"] = "task") -> np.ndarray:
    """Position Jacobian of a site, (B, 3, n) [m/rad]: J_frame + rotation of the lever arm.

    With r = R·offset (task axes), a point fixed to the frame moves as J_v − [r]× J_ω.
    ``axes="frame"`` gives its rows in the site frame's axes (τ = Jᵀ u for a force u in them).
    """
    import pinocchio as pin

    Q = np.atleast_2d(np.asarray(q, dtype=float))
    J = robot.frame_jacobian(Q, site.frame)
    if not any(site.offset) and axes == "task":
        return J
    m, d = robot.pin_model, pin.Data(robot.pin_model)
    fid = m.getFrameId(site.frame)
    R_task = robot.task_pose[0]
    out = np.empty_like(J)
    for b, qc in enumerate(robot._map.config(Q)):
        Jf = pin.computeFrameJacobian(m, d, qc, fid, pin.LOCAL_WORLD_ALIGNED)
        r = d.oMf[fid].rotation @ np.asarray(site.offset)
        Jw = R_task.T @ (Jf[3:] @ robot.G)
        r_task = R_task.T @ r
        out[b] = J[b] - np.cross(r_task[:, None], Jw, axis=0)
        if axes == "frame":  # rows in the frame's axes: (R_taskᵀ R_frame)ᵀ J
            out[b] = (R_task.T @ d.oMf[fid].rotation).T @ out[b]
    return out


def _jac(robot: Any, q: np.ndarray, site: ContactSite) -> np.ndarray:
    """The site's Jacobian in the axes its contact directions are given in."""
    return site_jacobian(robot, q, site, "task" if site.normal is None else "frame")


def push_direction(normal: np.ndarray, cone_deg: float, rng: np.random.Generator) -> np.ndarray:
    """A unit direction uniform on the cone of half-angle ``cone_deg`` [°] about −normal."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    a = rng.normal(size=3)
    a -= (a @ n) * n
    t = a / np.linalg.norm(a)
    cos_th = rng.uniform(np.cos(np.radians(cone_deg)), 1.0)
    return -cos_th * n + np.sqrt(max(0.0, 1.0 - cos_th ** 2)) * t


def site_link(robot: Any, site: ContactSite, rng: np.random.Generator | None = None) -> int:
    """The link a site is on, as the 1-based index of the last joint that moves it."""
    rng = np.random.default_rng(0) if rng is None else rng
    q = rng.uniform(-0.5, 0.5, size=robot.nv)
    cols = np.abs(site_jacobian(robot, q, site)[0]).max(axis=0)
    moving = np.nonzero(cols > 1e-9)[0]
    if moving.size == 0:
        raise ConfigError(f"contact site on frame {site.frame!r} does not move with any joint")
    return int(moving[-1]) + 1


class Collisions:
    """Seeded random contacts at link sites (external; τ = J_site(q)ᵀ F).

    Args:
        robot: The plant's robot model (frames and Jacobians).
        sites: Where contacts can happen.
        contacts: The contact schedule (see :meth:`random`).
        external: Label of the source (True: counts in τ_ext).
        lowering: ``"exact"`` (J_site at the true q, NumPy engine) or ``"reference"`` (J_site
            on the reference q, compiled loop; an approximation).
    """

    def __init__(self, robot: Any, sites: list[ContactSite], contacts: list[Contact],
                 external: bool = True, lowering: Lowering = "exact"):
        if lowering not in ("exact", "reference"):
            raise ConfigError(f"lowering must be 'exact' or 'reference', got {lowering!r}")
        self.robot, self.sites, self.contacts = robot, tuple(sites), tuple(contacts)
        self.external, self.lowering = bool(external), lowering
        self.links = tuple(site_link(robot, s) for s in self.sites)

    @staticmethod
    def schedule(n_sites: int, count: int, start: float, gap: tuple[float, float],
                 duration: tuple[float, float], peaks: list[float], shape: str,
                 rng: np.random.Generator, normals: list | None = None,
                 push_cone_deg: float = 90.0) -> list[Contact]:
        """``count`` contacts, one after another with a random gap [s] between them.

        ``normals``: per site its outward normal (frame axes) or None; a site with one gets
        pushes within ``push_cone_deg`` [°] of −normal, in its frame's axes.
        """
        out, t = [], start
        for _ in range(count):
            T = float(rng.uniform(*duration))
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            sh = shape if shape != "mixed" else ("half_sine", "trapezoid")[int(rng.integers(2))]
            site = int(rng.integers(n_sites))
            if normals is not None and normals[site] is not None:
                u = push_direction(np.asarray(normals[site]), push_cone_deg, rng)
            out.append(Contact(t, T, site, tuple(u.tolist()),
                               float(rng.choice(peaks)), sh))  # type: ignore[arg-type]
            t += T + float(rng.uniform(*gap))
        return out

    def compiled_reason(self, trajectory: Any) -> str | None:
        """Exact contacts, or contacts beside a task-space reference, run in Python."""
        if self.lowering == "exact":
            return ("collisions with lowering: exact take J_site at the true configuration "
                    "(lowering: reference runs them compiled, on the reference configuration)")
        if trajectory.sample(np.zeros(1)).space != "joint":
            return ("collisions are lowered on the joint-space reference; a task-space "
                    "trajectory runs them on the NumPy engine")
        return None

    def lowered(self, context: LoweringContext) -> Lowered:
        """The compiled form: joint torques on the joint-space reference configuration.

        An approximation (the true configuration differs by the tracking error); ``lowering:
        exact``, the default, runs on the NumPy engine.
        """
        def path(t: np.ndarray) -> np.ndarray:
            return np.asarray(context.trajectory.sample(t).pos, dtype=float)

        return Lowered("joint_torque", self.torque_profile(context.ts, path))

    def reset(self, rng: np.random.Generator) -> None:
        """The schedule is fixed at construction (its own seed); nothing to do."""

    def force(self, t: np.ndarray) -> np.ndarray:
        """Force of every contact at the times t, (len(t), n_contacts, 3) [N].

        In task axes, or the site frame's axes for a site with a surface normal.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((t.size, len(self.contacts), 3))
        for i, c in enumerate(self.contacts):
            out[:, i] = (c.peak_N * pulse((t - c.t0) / c.duration, c.shape))[:, None] * np.asarray(
                c.direction)
        return out

    def torque_at(self, t: float, q: np.ndarray) -> np.ndarray:
        """τ = Σ J_site(q)ᵀ F at time t [s] for the states q (B, n) [N·m]."""
        tau = np.zeros(np.atleast_2d(q).shape)
        for c in self.contacts:
            s = (t - c.t0) / c.duration
            if 0.0 <= s <= 1.0:
                F = c.peak_N * float(pulse(np.array([s]), c.shape)[0]) * np.asarray(c.direction)
                tau += np.einsum("bjn,j->bn", _jac(self.robot, q, self.sites[c.site]), F)
        return tau

    def apply(self, t: float, q: np.ndarray, v: np.ndarray, terms: DynamicsTerms) -> Effect:
        """The contacts' joint torque at the true state (link forces are not end-effector F)."""
        return Effect(tau=self.torque_at(t, q))

    def torque_profile(self, ts: np.ndarray, q_at: Callable[[np.ndarray], np.ndarray]
                       ) -> np.ndarray:
        """τ at the times ts on a given configuration path, (len(ts), B, n) [N·m].

        Args:
            ts: Times [s], shape (KS,).
            q_at: ``q_at(t)`` → joint positions (len(t), B, n) [rad] at times t; evaluated
                only while a contact acts. The compiled loop passes the reference path.
        """
        _, B, n = np.shape(q_at(ts[:1]))
        out = np.zeros((ts.size, B, n))
        for c in self.contacts:
            idx = np.nonzero((ts >= c.t0) & (ts <= c.t0 + c.duration))[0]
            if idx.size == 0:
                continue
            F = c.peak_N * pulse((ts[idx] - c.t0) / c.duration, c.shape)[:, None] * np.asarray(
                c.direction)
            q = np.asarray(q_at(ts[idx]), dtype=float)
            J = _jac(self.robot, q.reshape(-1, n), self.sites[c.site])
            out[idx] += np.einsum("kbjn,kj->kbn", J.reshape(idx.size, B, 3, n), F)
        return out


def lowering_error(collisions: Collisions, t: np.ndarray, q: np.ndarray,
                   tau: np.ndarray) -> np.ndarray:
    """Per contact, max_k ‖τ_k − τ_exact,k‖∞ / max_k ‖τ_exact,k‖∞ [-] over its samples.

    Args:
        collisions: The contacts.
        t: Logged times (T,) [s].
        q: Logged true joint positions (T, n) [rad].
        tau: The contact torque that acted (T, n) [N·m] (the log's ``tau_ext`` when the
            collisions are its only external source).

    Returns:
        Shape (n_contacts,); NaN for a contact with no logged sample or zero exact torque.
    """
    out = np.full(len(collisions.contacts), np.nan)
    for i, c in enumerate(collisions.contacts):
        idx = np.nonzero((t >= c.t0) & (t <= c.t0 + c.duration))[0]
        if idx.size == 0:
            continue
        one = Collisions(collisions.robot, list(collisions.sites), [c])
        exact = one.torque_profile(t[idx], lambda tt: q[np.searchsorted(t, tt)][:, None])
        peak = np.abs(exact[:, 0]).max()
        if peak > 0:
            out[i] = np.abs(tau[idx] - exact[:, 0]).max() / peak
    return out


class SiteCfg(Strict):
    """A contact site: a frame, an offset [m], optionally the outward surface normal there.

    The normal is a unit vector in the frame's axes; the site's contacts then push into the
    surface.
    """

    frame: str
    offset: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    normal: Vec3 | None = None

    @model_validator(mode="after")
    def _unit(self) -> SiteCfg:
        if self.normal is not None and abs(float(np.linalg.norm(self.normal)) - 1.0) > 1e-3:
            raise ValueError(f"normal must be a unit vector, got {self.normal}")
        return self


class CollisionsCfg(Strict):
    """Random collision pulses at link sites: peaks [N], durations [s], gaps [s]."""

    type: Literal["collisions"]
    sites: list[SiteCfg] = Field(min_length=1)
    count: int = Field(10, ge=1, le=100_000)
    start: float = Field(1.0, ge=0)
    gap: tuple[float, float] = (1.0, 2.0)
    duration: tuple[float, float] = (0.02, 0.2)
    peak_force: list[float] = Field(default_factory=lambda: [5.0], min_length=1)
    shape: Literal["half_sine", "trapezoid", "mixed"] = "mixed"
    seed: int = Field(0, ge=0)
    external: bool = True
    lowering: Lowering = "exact"
    # half-angle [°] of the cone about -normal the pushes at sites with a normal lie in
    push_cone_deg: float = Field(90.0, gt=0, le=90)

    @model_validator(mode="after")
    def _ranges(self) -> CollisionsCfg:
        for name in ("gap", "duration"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"{name}: need 0 < min <= max, got [{lo}, {hi}]")
        if min(self.peak_force) <= 0:
            raise ValueError("peak_force: every level must be > 0 [N]")
        return self


@DISTURBANCES.register(CollisionsCfg)
def _from_config(dc: CollisionsCfg, robot: Any, where: str) -> Any:
    """The contact schedule drawn from the section's own seed."""
    names = set(robot.frame_names())
    sites = []
    for i, s in enumerate(dc.sites):
        if s.frame not in names:
            raise ConfigError(f"{where}.sites.{i}.frame: unknown frame {s.frame!r}; available: "
                              f"{', '.join(robot.frame_names())}")
        normal = None if s.normal is None else tuple(s.normal)
        sites.append(ContactSite(s.frame, tuple(s.offset), normal))  # type: ignore[arg-type]
    contacts = Collisions.schedule(len(sites), dc.count, dc.start, dc.gap, dc.duration,
                                   dc.peak_force, dc.shape, np.random.default_rng(dc.seed),
                                   [s.normal for s in sites], dc.push_cone_deg)
    return Collisions(robot, sites, contacts, external=dc.external, lowering=dc.lowering), 0.0
