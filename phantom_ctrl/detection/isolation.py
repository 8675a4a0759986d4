"""Isolation: the link in contact from the pattern of τ̂_ext.

A force on link k produces torque only at joints 1..k (τ = J_kᵀ F, the columns of J_k past k
are zero), so the contact link is estimated as the last joint whose residual is significant
(Haddadin, De Luca and Albu-Schäffer, "Robot Collisions", T-RO 2017, Sec. IV).

The pattern is read over the *alarm episode* (:func:`alarm_episode`: from the alarm until
every joint is back under its threshold), at the sample where the normalised residual
max_i |r_i| / c_i peaks (``rule="at_peak"``, the default): there the contact torque Jᵀ F
dominates the estimate's error most. ``rule="any"`` takes instead each joint's peak over the
samples, which can combine a distal joint's transient cross-talk (the observer's coupling and
the inertia error times the contact's acceleration) from one instant with the contact pattern
of another.

Contact-point isolation (:func:`fit_contact`, :class:`ContactFit`) matches the residual to a
point force instead: for each candidate point c on the links' surfaces (from the collision
geometry, :mod:`phantom_ctrl.model.surface`), a force F is fitted by weighted least squares,
r ≈ J_c(q)ᵀ F with weights 1 / c_i (the per-joint contact-free level), optionally pushing
into the surface (F·n_out ≤ 0); the isolated link is that of the best-fitting candidate. This
also separates contacts whose force passes nearly through their own joint's axis (that joint
sees no torque, so the last-significant-joint rule names an earlier link): the torques on the
joints before it still fix the line of action, and only points on that line fit.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from phantom_ctrl.errors import ConfigError, ShapeError

__all__ = ["isolate", "alarm_episode", "fit_contact", "ContactFit"]

Rule = Literal["at_peak", "any"]


def _check(r: np.ndarray, threshold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r = np.atleast_2d(np.asarray(r, dtype=float))
    c = np.asarray(threshold, dtype=float)
    if c.shape[-1] != r.shape[-1] or (c.ndim == 2 and c.shape[0] != r.shape[0]) or c.ndim > 2:
        raise ShapeError(f"residual has shape {r.shape}, thresholds {c.shape}: need (n,) or "
                         "one row per sample")
    if not (c > 0).all():
        raise ConfigError("isolation thresholds must be positive [N·m]")
    return r, np.broadcast_to(c, r.shape)


def isolate(r: np.ndarray, threshold: np.ndarray, rule: Rule = "at_peak") -> int:
    """The 1-based link in contact from residual samples r (T, n) or (n,) [N·m].

    ``threshold`` is (n,) or (T, n) [N·m]. With ``rule="at_peak"`` the significant joints
    are those over threshold at the sample of the largest normalised residual
    max_i |r_i| / c_i; with ``"any"``, those whose peak |r_i| over the samples exceeds c_i.
    The isolated link is the last significant joint (0 if none is).
    """
    r, c = _check(r, threshold)
    z = np.abs(r) / c
    if rule == "at_peak":
        sig = np.nonzero(z[int(np.argmax(z.max(axis=1)))] > 1.0)[0]
    elif rule == "any":
        sig = np.nonzero(z.max(axis=0) > 1.0)[0]
    else:
        raise ConfigError(f"isolation rule must be 'at_peak' or 'any', got {rule!r}")
    return int(sig[-1]) + 1 if sig.size else 0


def alarm_episode(r: np.ndarray, threshold: np.ndarray, start: int, max_len: int) -> slice:
    """The samples of the alarm episode that begins at index ``start`` of r (T, n) [N·m].

    From ``start`` up to (not including) the first later sample with every |r_i| ≤ c_i,
    at most ``max_len`` samples; at least the alarm sample itself.
    """
    r, c = _check(r, threshold)
    if not 0 <= start < r.shape[0] or max_len < 1:
        raise ShapeError(f"episode start {start} outside 0..{r.shape[0] - 1} or max_len < 1")
    end = min(r.shape[0], start + int(max_len))
    over = (np.abs(r[start:end]) > c[start:end]).any(axis=1)
    below = np.nonzero(~over[1:])[0]
    return slice(start, start + 1 + (int(below[0]) if below.size else end - start - 1))


def fit_contact(r: np.ndarray, threshold: np.ndarray, J: np.ndarray,
                normals: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares point-force fit of one residual sample at every candidate.

    Minimises Σ_i ((r_i − (J_cᵀ F)_i) / c_i)² over F for each candidate c; with ``normals``
    (P, 3) (outward, the axes of J) subject to F·n_c ≤ 0 (a push into the surface; the
    optimum of a violated half-space lies on its plane F·n_c = 0).

    Args:
        r: Residual (n,) [N·m].
        threshold: Per-joint weights' levels c (n,) [N·m], positive.
        J: Candidate position Jacobians (P, 3, n) [m/rad].
        normals: Outward unit normals (P, 3), or None for an unconstrained F.

    Returns:
        cost (P,) (the weighted squared residual, dimensionless) and F (P, 3) [N].
    """
    r2, c = _check(r, threshold)
    r1, c1 = r2[0], c[0]
    J = np.asarray(J, dtype=float)
    if r2.shape[0] != 1 or J.ndim != 3 or J.shape[1:] != (3, r1.size):
        raise ShapeError(f"fit_contact: need r (n,) and J (P, 3, n); got r {np.shape(r)}, "
                         f"J {J.shape}")
    if normals is not None and np.shape(normals) != (J.shape[0], 3):
        raise ShapeError(f"fit_contact: normals must be (P, 3) = ({J.shape[0]}, 3), got "
                         f"{np.shape(normals)}")
    b = r1 / c1
    A = np.swapaxes(J, 1, 2) / c1[None, :, None]  # (P, n, 3)
    F = np.einsum("pkn,n->pk", np.linalg.pinv(A, rcond=1e-10), b)
    if normals is not None:
        N = np.asarray(normals, dtype=float)
        bad = np.einsum("pk,pk->p", F, N) > 0
        if bad.any():
            Nb = N[bad]
            a = np.where(np.abs(Nb[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]),
                         np.array([[0.0, 1.0, 0.0]]))
            e1 = np.cross(Nb, a)
            e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
            E = np.stack([e1, np.cross(Nb, e1)], axis=2)  # (p, 3, 2), spans the plane ⊥ n
            AE = A[bad] @ E
            F[bad] = np.einsum("pkj,pj->pk", E,
                               np.einsum("pjn,n->pj", np.linalg.pinv(AE, rcond=1e-10), b))
    res = b[None] - np.einsum("pnk,pk->pn", A, F)
    return np.einsum("pn,pn->p", res, res), F


class ContactFit:
    """Contact-point isolation on a robot's link surfaces.

    Args:
        robot: The robot model (its collision geometry gives the candidate surfaces).
        per_link: Candidate points per link (seeded, :func:`~phantom_ctrl.model.surface.
            sample_surface`).
        seed: Seed of the candidates' draw.
        links: The 1-based links to consider (default: every moving link with geometry).
        unilateral: Constrain the fitted force to push into the surface (F·n_out ≤ 0).
        points: Explicit candidates (:class:`~phantom_ctrl.model.surface.SurfacePoints`)
            instead of the draw.

    Raises:
        ModelError: If the robot has no collision geometry.
    """

    def __init__(self, robot: Any, per_link: int = 300, seed: int = 0,
                 links: list[int] | None = None, unilateral: bool = False,
                 points: Any = None):
        from phantom_ctrl.model.surface import sample_surface

        self.robot, self.unilateral = robot, bool(unilateral)
        self.points = sample_surface(robot, per_link, seed, links) if points is None else points

    def costs(self, q: np.ndarray, r: np.ndarray, threshold: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """Per candidate, the fit's cost summed over samples, and the forces (K, P, 3) [N].

        ``q`` (K, n) [rad] are the measured configurations of the residual samples r (K, n)
        [N·m] (or (n,) each); a force is fitted per sample at a fixed point.
        """
        from phantom_ctrl.model.surface import surface_jacobians

        Q, R = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(r, float))
        if Q.shape != R.shape:
            raise ShapeError(f"ContactFit: q {Q.shape} and r {R.shape} must match (K, n)")
        cost = np.zeros(len(self.points))
        forces = []
        c = np.broadcast_to(np.asarray(threshold, dtype=float), R.shape)
        for qk, rk, ck in zip(Q, R, c, strict=True):
            J, N = surface_jacobians(self.robot, qk, self.points)
            ck_cost, F = fit_contact(rk, ck, J, N if self.unilateral else None)
            cost += ck_cost
            forces.append(F)
        return cost, np.stack(forces)

    def isolate(self, q: np.ndarray, r: np.ndarray, threshold: np.ndarray) -> int:
        """The 1-based link of the best-fitting candidate for the samples (q, r)."""
        cost, _ = self.costs(q, r, threshold)
        return int(self.points.links[int(np.argmin(cost))])
