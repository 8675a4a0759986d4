"""A reference "hand-written" 1 kHz simulation loop on plain NumPy + Pinocchio (B = 1 run).

What a user would write without phantom_ctrl, for the controller and plant of the ``base:``
section of ``configs/panda_framework.yaml`` (``configs/ur5_framework.yaml`` for the UR5), so
that ``benchmarks/bench_robots.py`` can time it beside the library's compiled loop:

* plant: the true M q̈ = τ − nle − τ_fric with Stribeck friction (Eq. 5, σ = 2, sign(v)
  smoothed to tanh(v / smooth_velocity)), semi-implicit Euler v += h q̈, q += h v;
* estimate model: M̂ = M(q) (``mass_matrix: null``), Ŝq̇ = (1 − e) C q̇, ĝ = (1 − e) g;
* impedance law (Eq. 3) on the end-effector position, J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹:
  τ = M̂ J⁺(ẍ_d − J̇v) + Ŝq̇ + ĝ + Jᵀ(K(x_d − x) + D(ẋ_d − ẋ)) + τ_null − τ̂_NDOB,
  τ_null = τ0 − Jᵀf, τ0 = K_null(q_home − q) − D_null q̇,
  f = (J M̂⁻¹ Jᵀ + μI)⁻¹ J M̂⁻¹ τ0, μ = λ² tr(M̂⁻¹)/n (dynamically consistent projector);
* NDOB (Eq. 7), explicit Euler as in ``phantom_ctrl/observers/ndob.py``: over the period
  with the applied τ, Ā = ½(M̂⁻¹_prev + M̂⁻¹), ā = ½[M̂⁻¹_prev(τ − n_prev) + M̂⁻¹(τ − n)],
  n = Ŝq̇ + ĝ, z ← z − hYā − hYĀ(z + p_prev), p = Yq̇, τ̂ = z + p (z0 = −Yq̇0, τ̂0 = 0).

Reference: the initial end-effector position held fixed plus a circle of radius 2 cm at
0.5 Hz in the world x–y plane through it, x_d = x0 + r[cos ωt − 1, sin ωt, 0] (ẋ_d, ẍ_d
analytic, sampled for the horizon before the loop, as the library does). The library run it
is compared against follows the figure-eight; the cost per period does not depend on the
shape. ``cfg["reference"]`` may replace it: a callable (t (K,), x0 (3,)) -> (x_d, ẋ_d, ẍ_d),
each (K, 3); ``cfg["v0"]`` sets a non-zero initial velocity (default 0).

Run: ``python benchmarks/handwritten.py`` (prints µs per period and the real-time factor).
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import yaml

from phantom_ctrl.resources import config_dir

CONFIGS = config_dir()
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _gain(value, m: int) -> np.ndarray:
    """A scalar (times I), an (m,) diagonal or an (m, m) matrix, as an (m, m) array."""
    a = np.asarray(value, dtype=float)
    return a * np.eye(m) if a.ndim == 0 else np.diag(a) if a.ndim == 1 else a


def load(robot_name: str) -> dict:
    """Model, data, frame id, start posture and gains of ``configs/<robot>_framework.yaml``."""
    from phantom_ctrl.model.home import home_posture
    from phantom_ctrl.model.loading import load_robot

    base = yaml.safe_load((CONFIGS / f"{robot_name}_framework.yaml").read_text())["base"]
    robot = load_robot(robot_name, base["robot"].get("ee_frame"))
    model = robot.pin_model
    assert np.array_equal(robot.G, np.eye(model.nv)), "hand-written loop assumes G = I"
    q0 = base["robot"].get("q0")
    q0 = home_posture(robot) if q0 is None else np.asarray(q0, dtype=float)
    est, fr, ctrl = base["estimate"], base["friction"], base["controller"]
    ns = ctrl["null_space"]
    ndob = next(o for o in base["observers"] if (o if isinstance(o, str) else o["name"]) == "ndob")
    ndob = {} if isinstance(ndob, str) else ndob.get("params", {})
    assert est.get("mass_matrix") is None and fr["enabled"] and ctrl["type"] == "impedance"
    assert ns.get("projector", "dynamic") == "dynamic" and ndob.get("M_hat") is None
    assert ndob.get("method", "explicit") == "explicit"
    K = _gain(ctrl["stiffness"], 3)
    D = 2.0 * np.sqrt(K) if ctrl.get("damping") is None else _gain(ctrl["damping"], 3)
    lam = ctrl.get("singular_damping")
    n = model.nv
    return dict(
        name=robot_name, model=model, data=model.createData(), fid=model.getFrameId(robot.ee_frame),
        q0=q0, q_home=q0.copy(), k_hat=1.0 - est["model_error"], K=K, D=D,
        lam=1e-2 if lam is None else float(lam),
        K_null=np.broadcast_to(np.asarray(ns.get("stiffness", 0.0), dtype=float), (n,)).copy(),
        D_null=np.broadcast_to(np.asarray(ns.get("damping", 0.0), dtype=float), (n,)).copy(),
        Y=_gain(ndob.get("Y", 0.0958), n),
        Fc=np.asarray(fr["Fc"], float), Fs=np.asarray(fr["Fs"], float),
        Fv=np.asarray(fr["Fv"], float), vs=np.asarray(fr["vs"], float),
        smooth_velocity=fr.get("smooth_velocity"),
    )


def circle(t: np.ndarray, x0: np.ndarray, r: float = 0.02, f: float = 0.5):
    """x_d, ẋ_d, ẍ_d (K, 3) of the 2 cm, 0.5 Hz x–y circle through x0."""
    w = 2.0 * np.pi * f
    c, s, z = np.cos(w * t), np.sin(w * t), np.zeros_like(t)
    xd = x0 + r * np.stack([c - 1.0, s, z], axis=1)
    return xd, r * w * np.stack([-s, c, z], axis=1), -r * w * w * np.stack([c, s, z], axis=1)


def run(cfg: dict, duration: float = 20.0, dt: float = 1e-3, log_every: int = 10) -> np.ndarray:
    """Simulate one run; rows [t, q (n), v (n), τ (n), τ̂_NDOB (n)] every ``log_every`` periods."""
    model, data, fid = cfg["model"], cfg["data"], cfg["fid"]
    n, h, N = model.nv, dt, int(round(duration / dt))
    K, D, Kn, Dn, Y = (cfg[k] for k in ("K", "D", "K_null", "D_null", "Y"))
    qh, kh, lam2, I3 = cfg["q_home"], cfg["k_hat"], cfg["lam"] ** 2, np.eye(3)
    Fc, dF, Fv, vs = cfg["Fc"], cfg["Fs"] - cfg["Fc"], cfg["Fv"], cfg["vs"]
    sv = cfg["smooth_velocity"]
    q = np.array(cfg["q0"], dtype=float)
    v = np.zeros(n) if cfg.get("v0") is None else np.array(cfg["v0"], dtype=float)
    pin.framesForwardKinematics(model, data, q)
    x0 = data.oMf[fid].translation.copy()
    xr, vr, ar = cfg.get("reference", circle)(np.arange(N) * h, x0)
    log = np.empty((-(-N // log_every), 1 + 4 * n))
    tau, tau_hat = np.zeros(n), np.zeros(n)
    p = Y @ v
    z, Minv_prev, n_prev = -p, None, None  # NDOB reset: z0 = −Y q̇0, so τ̂0 = 0
    for k in range(N):
        pin.computeAllTerms(model, data, q, v)
        M = np.triu(data.M) + np.triu(data.M, 1).T  # computeAllTerms fills the upper triangle
        nle = data.nle
        x = pin.updateFramePlacement(model, data, fid).translation
        J = pin.getFrameJacobian(model, data, fid, LWA)[:3]
        Jdv = pin.getFrameClassicalAcceleration(model, data, fid, LWA).linear  # J̇v (a = 0)
        Jt, Minv, n_hat = J.T, np.linalg.inv(M), kh * nle  # M̂ = M; Ŝq̇ + ĝ = (1 − e)·nle
        if k > 0:  # NDOB, explicit Euler over the last period (trapezoidal averages, see above)
            a_bar = 0.5 * (Minv_prev @ (tau - n_prev) + Minv @ (tau - n_hat))
            z = z - h * (Y @ a_bar) - h * (Y @ (0.5 * (Minv_prev + Minv)) @ (z + p))
            p = Y @ v
            tau_hat = z + p
        Minv_prev, n_prev = Minv, n_hat
        F = K @ (xr[k] - x) + D @ (vr[k] - J @ v)
        qdd_ref = Jt @ np.linalg.solve(J @ Jt + lam2 * I3, ar[k] - Jdv)
        tau0 = Kn * (qh - q) - Dn * v
        X = Minv @ np.column_stack([tau0, Jt])
        mu = lam2 * np.trace(Minv) / n
        f = np.linalg.solve(J @ X[:, 1:] + mu * I3, J @ X[:, 0])
        tau = M @ qdd_ref + n_hat + Jt @ (F - f) + tau0 - tau_hat
        if k % log_every == 0:
            log[k // log_every] = np.concatenate([[k * h], q, v, tau, tau_hat])
        sgn = np.sign(v) if sv is None else np.tanh(v / sv)
        fric = sgn * (Fc + dF * np.exp(-((v / vs) ** 2))) + Fv * v
        v = v + h * (Minv @ (tau - nle - fric))
        q = q + h * v
    return log


if __name__ == "__main__":
    for name in ("panda", "ur5"):
        cfg = load(name)
        run(cfg, duration=1.0)  # warm-up
        t0 = time.perf_counter()
        run(cfg, duration=20.0)
        wall = time.perf_counter() - t0
        print(f"{name:6s} hand-written Pinocchio loop  {wall / 20000 * 1e6:5.1f} µs per period"
              f"  {20.0 / wall:5.1f}x real time")
