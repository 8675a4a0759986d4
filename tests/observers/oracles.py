"""Small vectorised NumPy reference implementations of the observers' updates (test oracles).

The library writes each observer's step once, as compiled code (``ndob_step`` …); these are
independent NumPy versions of the same equations over a batch (B, n), to test those steps
against. Each oracle owns its state and is driven like an observer: ``reset``, ``update``.
"""

from __future__ import annotations

import numpy as np


def mv(A, x):
    """A x for (n, n) or (B, n, n) A and (B, n) x."""
    return x @ A.T if A.ndim == 2 else (A @ x[..., None])[..., 0]


class Averages:
    """Ā, ā, δ of the estimate's inverse inertia over one ZOH period (the module docstring)."""

    def __init__(self, M_const=None):
        self.const = M_const

    def reset(self, terms0):
        M = terms0.M if self.const is None else np.broadcast_to(self.const, terms0.M.shape)
        self.M = np.array(M)
        self.A = np.linalg.inv(self.M)
        self.n = terms0.Cv + terms0.g

    def step(self, tau, terms):
        n_new, n_prev = terms.Cv + terms.g, self.n
        A_prev = self.A
        if self.const is None:
            self.M = np.array(terms.M)
            self.A = np.linalg.inv(self.M)
        a_prev, a_new = mv(A_prev, tau - n_prev), mv(self.A, tau - n_new)
        self.n = n_new
        return 0.5 * (A_prev + self.A), 0.5 * (a_prev + a_new), a_new - a_prev


class NDOB:
    def __init__(self, obs):
        self.Y, self.explicit = obs.Y, obs.method == "explicit"
        self.acc = Averages(obs.M_hat)

    def reset(self, state0, terms0):
        self.acc.reset(terms0)
        self.p = mv(self.Y, state0.v)
        self.z = -self.p

    def update(self, state, tau, terms, dt):
        A_bar, a_bar, _ = self.acc.step(tau, terms)
        L = self.Y @ A_bar
        p = mv(self.Y, state.v)
        forcing = dt * mv(self.Y, a_bar)
        if self.explicit:
            z = self.z - forcing - dt * mv(L, self.z + self.p)
        else:
            W = np.linalg.inv(np.eye(self.Y.shape[0]) + dt * L)
            z = mv(W, self.z - forcing - dt * mv(L, p))
        self.z, self.p = z, p
        return z + p


class GMO:
    def __init__(self, obs):
        self.K_O, self.form = obs.K_O, obs.form

    def reset(self, state0, terms0):
        self.M, self.v = np.array(terms0.M), np.array(state0.v)
        self.w, self.r = terms0.Cv + terms0.g, np.zeros_like(state0.v)

    def update(self, state, tau, terms, dt):
        a = np.exp(-self.K_O * dt) if self.form == "B" else 1.0 - self.K_O * dt
        w = terms.Cv + terms.g
        x = mv(0.5 * (terms.M + self.M), state.v - self.v) / dt - tau + 0.5 * (w + self.w)
        self.r = a * self.r + (1.0 - a) * x
        self.M, self.v, self.w = np.array(terms.M), np.array(state.v), w
        return self.r


class ESO:
    def __init__(self, obs):
        self.obs, self.acc = obs, Averages()

    def reset(self, state0, terms0):
        self.acc.reset(terms0)
        order = self.obs.order
        z = np.zeros(state0.v.shape + (order,))
        z[..., 0] = state0.v if order == 2 else state0.q
        if order == 3:
            z[..., 1] = state0.v
        self.z = z

    def update(self, state, tau, terms, dt):
        Phi, Gamma, gain = self.obs.discrete_model(dt)
        _, a_bar, delta = self.acc.step(tau, terms)
        z_bar = self.z @ Phi.T + a_bar[..., None] * Gamma
        if self.obs.order == 3:
            z_bar[..., 0] -= (dt * dt / 12.0) * delta
        y = state.v if self.obs.order == 2 else state.q
        self.z = z_bar + (y - z_bar[..., 0])[..., None] * gain
        return mv(self.acc.M, self.z[..., -1])


class DKF:
    def __init__(self, obs):
        self.obs, self.acc = obs, Averages()

    def reset(self, state0, terms0):
        self.acc.reset(terms0)
        B, n = state0.v.shape
        self.x = np.concatenate([state0.v, np.zeros((B, n))], 1)
        p0 = np.zeros((2 * n, 2 * n))
        p0[:n, :n] = np.diag(self.obs.r)
        self.P = np.broadcast_to(p0, (B, 2 * n, 2 * n)).copy()

    def update(self, state, tau, terms, dt):
        n = self.obs.n
        A_bar, a_bar, _ = self.acc.step(tau, terms)
        F, Q, R = self.obs.discrete_model(A_bar, self.acc.M, dt)
        x_pred = (F @ self.x[..., None])[..., 0]
        x_pred[:, :n] += dt * a_bar
        P_pred = F @ self.P @ np.swapaxes(F, -1, -2) + Q
        S = P_pred[:, :n, :n] + R
        K = np.swapaxes(np.linalg.solve(S, P_pred[:, :n, :]), -1, -2)
        self.x = x_pred + (K @ (state.v - x_pred[:, :n])[..., None])[..., 0]
        IKC = np.broadcast_to(np.eye(2 * n), P_pred.shape).copy()
        IKC[:, :, :n] -= K
        P = IKC @ P_pred @ np.swapaxes(IKC, -1, -2) + (K * self.obs.r) @ np.swapaxes(K, -1, -2)
        self.P = 0.5 * (P + np.swapaxes(P, -1, -2))
        return self.x[:, n:]


class SMO:
    def __init__(self, obs):
        self.obs = obs

    def reset(self, state0, terms0):
        self.M, self.v = np.array(terms0.M), np.array(state0.v)
        self.w = terms0.Cv + terms0.g
        self.P, self.Ph, self.zeta = (np.zeros_like(state0.v) for _ in range(3))

    def update(self, state, tau, terms, dt):
        o = self.obs
        w = terms.Cv + terms.g
        x = mv(0.5 * (terms.M + self.M), state.v - self.v) / dt - tau + 0.5 * (w + self.w)
        self.P = self.P + dt * x
        sigma = self.P - self.Ph
        sgn = np.sign(sigma)
        r = self.zeta + o.K1 * sigma + o.S1 * np.sqrt(np.abs(sigma)) * sgn
        self.Ph = self.Ph + dt * r
        self.zeta = self.zeta + dt * (o.K2 * sigma + o.S2 * sgn)
        self.M, self.v, self.w = np.array(terms.M), np.array(state.v), w
        return r


ORACLES = {"ndob": NDOB, "gmo": GMO, "eso": ESO, "eso_position": ESO, "dkf": DKF, "smo": SMO}
