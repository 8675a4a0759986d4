"""One-hidden-layer tanh network: parameter layout, forward pass, Nguyen-Widrow init, Jacobian.

The network works on mapminmax-scaled inputs ``x~`` and produces scaled outputs ``y~``
(Fig. 1 of the paper; docs/algorithms.md §4-5):

    y~ = W2 tanh(W1 x~ + b1) + b2 [+ W21 x~]     (the bracket only for the cascade-forward net)

and the prediction in target units is ``y = g * y~ + c`` with the reverse-mapminmax gain ``g``.
Errors ``e = t - y`` are in target units, so the Jacobian ``J = de/dw`` carries ``g`` per output.

Parameters are packed into one vector ``w = [vec(W1b), vec(W2b)]`` (row-major) where
``W1b = [W1 | b1]`` has shape ``(H, n_in + 1)`` and ``W2b = [W2 | b2 | W21]`` has shape
``(n_out, H + 1 [+ n_in])``. This layout makes the Gauss-Newton matrix ``J^T J`` cheap: every
output shares the hidden-layer features, so ``J^T J`` follows from one Gram matrix of
``[d (x) z, h, 1, x~]`` (see :mod:`phantom_ctrl.learning.least_squares`).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from phantom_ctrl.jit import njit

__all__ = [
    "TanhNetwork",
    "network_step",
    "NetworkModel",
    "Posterior",
    "network_std_step",
    "std_work_size",
    "NetLayout",
    "initnw",
    "hidden",
    "output",
    "forward",
    "errors",
    "jacobian",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NetLayout:
    """Sizes of a one-hidden-layer network.

    Attributes:
        n_in: Number of inputs.
        n_hidden: Number of tanh hidden units ``H``.
        n_out: Number of linear outputs.
        direct: Whether direct input-to-output weights ``W21`` exist (cascade-forward net).
    """

    n_in: int
    n_hidden: int
    n_out: int
    direct: bool = False

    @property
    def n_hidden_params(self) -> int:
        """Number of hidden-layer weights and biases, ``H (n_in + 1)``."""
        return self.n_hidden * (self.n_in + 1)

    @property
    def n_out_cols(self) -> int:
        """Parameters per output: ``H + 1`` (plus ``n_in`` with the direct connection)."""
        return self.n_hidden + 1 + (self.n_in if self.direct else 0)

    @property
    def n_params(self) -> int:
        """Total number of weights and biases (123 for 6-12-3, 141 for the cascade)."""
        return self.n_hidden_params + self.n_out * self.n_out_cols

    def unpack(self, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Split ``w`` into views ``W1b (H, n_in + 1)`` and ``W2b (n_out, n_out_cols)``."""
        nh = self.n_hidden_params
        w1b = w[:nh].reshape(self.n_hidden, self.n_in + 1)
        return w1b, w[nh:].reshape(self.n_out, self.n_out_cols)


def initnw(layout: NetLayout, rng: np.random.Generator) -> FloatArray:
    """Nguyen-Widrow initialisation (MATLAB ``initnw``) for inputs scaled to [-1, 1].

    Hidden layer: ``w_mag = 0.7 H^(1/n_in)``, rows of ``W1`` are random directions of norm
    ``w_mag``, ``b1 = w_mag linspace(-1, 1, H) sign(W1[:, 0])``; both are then scaled by 2, the
    half-width of tanh's active range [-2, 2]. Output layer (linear): uniform [-1, 1] (``rands``).

    Args:
        layout: Network sizes.
        rng: Source of randomness.

    Returns:
        The packed parameter vector, shape ``(layout.n_params,)``.
    """
    n_h, n_in = layout.n_hidden, layout.n_in
    w_mag = 0.7 * n_h ** (1.0 / n_in)
    direction = rng.uniform(-1.0, 1.0, size=(n_h, n_in))
    norms = np.linalg.norm(direction, axis=1, keepdims=True)
    w1 = w_mag * direction / np.where(norms > 0, norms, 1.0)
    ramp = np.linspace(-1.0, 1.0, n_h) if n_h > 1 else np.zeros(1)
    b1 = w_mag * ramp * np.sign(w1[:, 0])
    w1b = 2.0 * np.column_stack([w1, b1])
    w2b = rng.uniform(-1.0, 1.0, size=(layout.n_out, layout.n_out_cols))
    return np.concatenate([w1b.ravel(), w2b.ravel()])


def hidden(layout: NetLayout, w: FloatArray, xs: FloatArray) -> FloatArray:
    """Hidden activations ``h = tanh(W1 x~ + b1)``, shape ``(n_samples, H)``."""
    w1b = layout.unpack(w)[0]
    return np.tanh(xs @ w1b[:, :-1].T + w1b[:, -1])


def output(layout: NetLayout, w: FloatArray, xs: FloatArray, h: FloatArray) -> FloatArray:
    """Scaled output ``y~ = W2 h + b2 [+ W21 x~]`` from the hidden activations ``h``."""
    w2b, n_h = layout.unpack(w)[1], layout.n_hidden
    ys = h @ w2b[:, :n_h].T + w2b[:, n_h]
    return ys + xs @ w2b[:, n_h + 1 :].T if layout.direct else ys


#: The fitted network's arrays, as the compiled steps take them (one form for the Python
#: batch and the 1 kHz loop, whose network bundle has the same fields): the input map
#: c_x, g_x (n_in,), W1 (H, n_in), b1 (H,), W2 (n_out, H), b2 (n_out,), whether the direct
#: input-output weights W_direct (n_out, n_in) act, the output map g_y, c_y (n_out,) and
#: whether x~ is clipped to the training range.
NetworkModel = namedtuple("NetworkModel", "x_offset x_gain W1 b1 W2 b2 direct W_direct y_gain "
                                          "y_offset clip")
#: The weight posterior of a Bayesian network: Σ = A⁻¹ (packed order) and the noise
#: variance per output σ²_o [target units²].
Posterior = namedtuple("Posterior", "Sigma noise_var")


@njit(cache=True, _nrt=False)
def network_step(net, xin, xs, h, out):  # pragma: no cover - compiled
    """One sample of the fitted network ``net`` into ``out`` (the :class:`TanhNetwork` formula).

    x~ = (x − c_x)/g_x (0 where g_x = 0), clipped to [−1, 1] (the training range) when
    ``clip`` (:func:`network_std_step` then scales the std by 1 + the distance outside it),
    h = tanh(W1 x~ + b1), y = g_y (W2 h + b2 [+ W_d x~]) + c_y; xs (n_in,), h (H,) are scratch.
    ``net`` is a :data:`NetworkModel` (or a bundle with its fields).
    """
    x_offset, x_gain, W1, b1, W2, b2 = net.x_offset, net.x_gain, net.W1, net.b1, net.W2, net.b2
    direct, W_direct, y_gain, y_offset, clip = (net.direct, net.W_direct, net.y_gain,
                                                net.y_offset, net.clip)
    n_in = W1.shape[1]
    for c in range(n_in):
        xs[c] = 0.0 if x_gain[c] == 0.0 else (xin[c] - x_offset[c]) / x_gain[c]
        if clip:
            xs[c] = min(1.0, max(-1.0, xs[c]))
    for j in range(W1.shape[0]):
        s = 0.0
        for c in range(n_in):
            s += xs[c] * W1[j, c]
        h[j] = math.tanh(s + b1[j])
    for o in range(W2.shape[0]):
        s = 0.0
        for j in range(W1.shape[0]):
            s += h[j] * W2[o, j]
        s += b2[o]
        if direct:
            d = 0.0
            for c in range(n_in):
                d += xs[c] * W_direct[o, c]
            s += d
        out[o] = s * y_gain[o] + y_offset[o]


def std_work_size(layout: NetLayout) -> int:
    """Length of the scratch array ``work`` of :func:`network_std_step`."""
    return layout.n_hidden * (layout.n_hidden + 1) + layout.n_in + 1 + layout.n_out_cols


@njit(cache=True, _nrt=False)
def network_std_step(net, post, xin, xs, h, work, out, std):  # pragma: no cover - compiled
    """One sample's prediction into ``out`` and its predictive std into ``std`` [target units].

    The evidence framework's Laplace approximation (MacKay 1992; docs/algorithms.md,
    "Predictive std of the Bayesian network"): var_o = σ²_o + g_oᵀ Σ g_o, with Σ = A⁻¹ the
    weight-posterior covariance (packed order of :class:`NetLayout`) and g_o = ∂y_o/∂w the
    output's Jacobian row in target units: g_y[o] a_j z_c on the hidden weights
    (a_j = W2[o, j] (1 − h_j²), z = [x~, 1]) and g_y[o] b on output o's own block
    (b = [h, 1 (, x~)]), zero elsewhere. The hidden-hidden part is shared by the outputs
    through K[j, k] = Σ_cc' z_c Σ[(j, c), (k, c')] z_c', so a sample costs about
    (H (n_in + 1))² / 2 + n_out H (n_in + 1)(H + 1) multiply-adds instead of n_out n_params².
    ``post`` (a :data:`Posterior`, or a bundle with its fields) holds Σ and σ²_o (n_out,);
    ``work`` (:func:`std_work_size`) is scratch. A constant output (g_y = 0) has std 0.
    """
    network_step(net, xin, xs, h, out)
    W1, W2, direct, y_gain, clip = net.W1, net.W2, net.direct, net.y_gain, net.clip
    x_offset, x_gain = net.x_offset, net.x_gain
    Sigma, noise_var = post.Sigma, post.noise_var
    n_h, n_in, n_out = W1.shape[0], W1.shape[1], W2.shape[0]
    nz, n_cols = n_in + 1, n_h + 1 + (n_in if direct else 0)
    nh = n_h * nz
    K = work[: n_h * n_h]
    d = work[n_h * n_h : n_h * (n_h + 1)]
    z = work[n_h * (n_h + 1) : n_h * (n_h + 1) + nz]
    b = work[n_h * (n_h + 1) + nz : n_h * (n_h + 1) + nz + n_cols]
    for c in range(n_in):
        z[c] = xs[c]
    z[n_in] = 1.0
    for j in range(n_h):
        d[j] = 1.0 - h[j] * h[j]
        b[j] = h[j]
    b[n_h] = 1.0
    if direct:
        for c in range(n_in):
            b[n_h + 1 + c] = xs[c]
    for j in range(n_h):  # K (symmetric)
        for k in range(j, n_h):
            s = 0.0
            for c in range(nz):
                r = 0.0
                for c2 in range(nz):
                    r += Sigma[j * nz + c, k * nz + c2] * z[c2]
                s += z[c] * r
            K[j * n_h + k] = s
            K[k * n_h + j] = s
    for o in range(n_out):
        if y_gain[o] == 0.0:
            std[o] = 0.0
            continue
        start = nh + o * n_cols
        var = 0.0
        for j in range(n_h):
            r = 0.0  # (K a)_j
            for k in range(n_h):
                r += K[j * n_h + k] * W2[o, k] * d[k]
            uj = 0.0  # u_j = Σ_c z_c Σ[(j, c), start + m] b_m
            for c in range(nz):
                row = j * nz + c
                q = 0.0
                for m in range(n_cols):
                    q += Sigma[row, start + m] * b[m]
                uj += z[c] * q
            var += W2[o, j] * d[j] * (r + 2.0 * uj)
        for m in range(n_cols):  # b^T Σ_oo b
            r = 0.0
            for m2 in range(n_cols):
                r += Sigma[start + m, start + m2] * b[m2]
            var += b[m] * r
        std[o] = math.sqrt(noise_var[o] + y_gain[o] * y_gain[o] * max(var, 0.0))
        if clip:  # outside the training range the std grows with the distance from it
            std[o] *= 1.0 + _excess(x_offset, x_gain, W1, W2, xin, o)


@njit(cache=True, _nrt=False)
def _excess(x_offset, x_gain, W1, W2, xin, o):  # pragma: no cover - compiled
    """How far output o's inputs lie outside the training range, in half-ranges (max, ≥ 0).

    Only the inputs output o depends on count (a hidden unit with W2[o, j] ≠ 0 and
    W1[j, c] ≠ 0): a joint-wise network's joint is not flagged for another joint's inputs.
    """
    e = 0.0
    for c in range(W1.shape[1]):
        if x_gain[c] == 0.0:
            continue
        d = abs((xin[c] - x_offset[c]) / x_gain[c]) - 1.0
        if d <= e:
            continue
        for j in range(W1.shape[0]):
            if W2[o, j] != 0.0 and W1[j, c] != 0.0:
                e = d
                break
    return e


def _std_rows(net: TanhNetwork, Sigma: FloatArray, noise_var: FloatArray, X: FloatArray,
              chunk_rows: int = 4096) -> FloatArray:
    """The predictive std of :func:`network_std_step` for many rows at once [target units].

    The same formula, as matrix products (BLAS) over chunks of rows instead of one compiled
    sample at a time: for output o, the Jacobian rows G = [a (x) z, b] (the non-zero part of
    g_o, a = W2[o] (1 - h^2)) and var = rowsum((G Σ_o) G) with Σ_o the covariance's block of
    those weights. The sums run in another order than the compiled step's, so the two agree
    to the conditioning of the quadratic form (≈ 1e-8 relative where Σ is ill-conditioned):
    for offline statistics (the calibrated threshold), not where the engines must agree.
    """
    W1, W2, y_gain = net.W1, net.W2, np.asarray(net.y_gain, dtype=float)
    n_h, n_in = W1.shape
    n_out, direct = W2.shape[0], net.W_direct is not None
    nh, n_cols = n_h * (n_in + 1), n_h + 1 + (n_in if direct else 0)
    blocks = [np.r_[0:nh, nh + o * n_cols : nh + (o + 1) * n_cols] for o in range(n_out)]
    sigma = [Sigma[np.ix_(i, i)] for i in blocks]
    # which inputs each output depends on (the clipped std's distance, as _excess)
    uses = ((W2 != 0.0)[:, :, None] & (W1 != 0.0)[None]).any(axis=1) & (net.x_gain != 0.0)
    std = np.empty((X.shape[0], n_out))
    for start in range(0, X.shape[0], chunk_rows):
        x = X[start : start + chunk_rows]
        xs = np.divide(x - net.x_offset, net.x_gain, out=np.zeros_like(x),
                       where=net.x_gain != 0.0)
        if net.clip:
            excess = np.abs(xs) - 1.0
            xs = np.clip(xs, -1.0, 1.0)
        h = np.tanh(xs @ W1.T + net.b1)
        ones = np.ones((x.shape[0], 1))
        z, b = np.hstack([xs, ones]), np.hstack([h, ones, xs] if direct else [h, ones])
        for o in range(n_out):
            rows = std[start : start + x.shape[0], o]
            if y_gain[o] == 0.0:
                rows[:] = 0.0
                continue
            a = W2[o] * (1.0 - h * h)
            G = np.hstack([(a[:, :, None] * z[:, None, :]).reshape(x.shape[0], nh), b])
            var = np.einsum("ni,ni->n", G @ sigma[o], G)
            rows[:] = np.sqrt(noise_var[o] + y_gain[o] ** 2 * np.maximum(var, 0.0))
            if net.clip:
                far = np.where(uses[o], excess, 0.0).max(axis=1, initial=0.0)
                rows *= 1.0 + far
    return std


@njit(cache=True)
def _predict_std_batch(net, post, X):  # pragma: no cover - compiled
    n_h, n_in, n_out = net.W1.shape[0], net.W1.shape[1], net.W2.shape[0]
    out, std = np.empty((X.shape[0], n_out)), np.empty((X.shape[0], n_out))
    xs, h = np.empty(n_in), np.empty(n_h)
    work = np.empty(n_h * (n_h + 1) + n_in + 1 + n_h + 1 + (n_in if net.direct else 0))
    for k in range(X.shape[0]):
        network_std_step(net, post, X[k], xs, h, work, out[k], std[k])
    return out, std


@njit(cache=True)
def _predict_batch(net, X):  # pragma: no cover - compiled
    out = np.empty((X.shape[0], net.W2.shape[0]))
    xs, h = np.empty(net.W1.shape[1]), np.empty(net.W1.shape[0])
    for k in range(X.shape[0]):
        network_step(net, X[k], xs, h, out[k])
    return out


@dataclass(frozen=True)
class TanhNetwork:
    """A fitted one-hidden-layer tanh network with its input and output maps, as arrays.

    y = g_y ⊙ (W2 tanh(W1 x~ + b1) + b2 [+ W_d x~]) + c_y,  x~ = (x − c_x) / g_x (0 where
    g_x = 0): what :meth:`BayesianMLPRegressor.predict` evaluates, for compiled evaluation.

    Attributes:
        x_offset, x_gain: Input map (n_in,) in input units.
        W1, b1: Hidden layer (H, n_in), (H,).
        W2, b2: Output layer (n_out, H), (n_out,).
        W_direct: Direct input-output weights (n_out, n_in) of a cascade net, or None.
        y_gain, y_offset: Output map (n_out,) in target units.
        clip: Whether x~ is clipped to [−1, 1], the training range: outside its data the
            network holds its edge value instead of extrapolating.
    """

    x_offset: FloatArray
    x_gain: FloatArray
    W1: FloatArray
    b1: FloatArray
    W2: FloatArray
    b2: FloatArray
    W_direct: FloatArray | None
    y_gain: FloatArray
    y_offset: FloatArray
    clip: bool = False

    @classmethod
    def from_packed(cls, layout: NetLayout, w: FloatArray, x_map: Any, y_map: Any,
                    clip: bool = False) -> TanhNetwork:
        """Unpack the parameter vector ``w`` of ``layout`` with the fitted maps."""
        w1b, w2b = layout.unpack(w)
        n_h = layout.n_hidden
        direct = w2b[:, n_h + 1 :] if layout.direct else None
        return cls(x_map.offset, x_map.gain, w1b[:, :-1], w1b[:, -1], w2b[:, :n_h],
                   w2b[:, n_h], direct, y_map.gain, y_map.offset, bool(clip))

    def step_arguments(self) -> tuple:
        """The parameters as :func:`network_step` takes them (contiguous float arrays)."""
        c = np.ascontiguousarray
        direct = self.W_direct is not None
        Wd = c(self.W_direct) if direct else np.zeros((self.W2.shape[0], self.W1.shape[1]))
        return (c(self.x_offset, dtype=float), c(self.x_gain, dtype=float), c(self.W1), c(self.b1),
                c(self.W2), c(self.b2), direct, Wd, c(self.y_gain, dtype=float),
                c(self.y_offset, dtype=float), bool(self.clip))

    def predict(self, X: FloatArray) -> FloatArray:
        """Outputs (N, n_out) in target units for inputs X (N, n_in), compiled."""
        return _predict_batch(NetworkModel(*self.step_arguments()),
                              np.ascontiguousarray(X, dtype=float))

    def predict_std(
        self, X: FloatArray, Sigma: FloatArray, noise_var: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Outputs and predictive stds (N, n_out) [target units] (:func:`network_std_step`).

        Args:
            X: Inputs (N, n_in).
            Sigma: Weight-posterior covariance A⁻¹ (n_params, n_params), packed order.
            noise_var: Noise variance per output (n_out,) [target units²].
        """
        c = np.ascontiguousarray
        return _predict_std_batch(NetworkModel(*self.step_arguments()),
                                  Posterior(c(Sigma, dtype=float), c(noise_var, dtype=float)),
                                  c(X, dtype=float))

    def std_many(self, X: FloatArray, Sigma: FloatArray, noise_var: FloatArray) -> FloatArray:
        """The stds of :meth:`predict_std` (N, n_out) [target units] for many rows at once.

        By matrix products (:func:`_std_rows`), for offline statistics over many rows.
        """
        return _std_rows(self, np.asarray(Sigma, dtype=float),
                         np.asarray(noise_var, dtype=float), np.asarray(X, dtype=float))


def forward(layout: NetLayout, w: FloatArray, xs: FloatArray) -> FloatArray:
    """Scaled network output ``y~`` (shape ``(n_samples, n_out)``) for scaled inputs ``xs``."""
    return output(layout, w, xs, hidden(layout, w, xs))


def _out_features(layout: NetLayout, xs: FloatArray, h: FloatArray) -> FloatArray:
    """Features seen by the output layer, ``b = [h, 1, x~]`` (``x~`` only if direct)."""
    ones = np.ones((xs.shape[0], 1))
    return np.hstack([h, ones, xs] if layout.direct else [h, ones])


def errors(
    layout: NetLayout, w: FloatArray, xs: FloatArray, t: FloatArray, gain: FloatArray,
    offset: FloatArray,
) -> FloatArray:
    """Errors ``e = t - (g y~ + c)`` in target units, shape ``(n_samples, n_out)``."""
    return t - (forward(layout, w, xs) * gain + offset)


def jacobian(layout: NetLayout, w: FloatArray, xs: FloatArray, gain: FloatArray) -> FloatArray:
    """Dense Jacobian ``de/dw`` of the errors, rows ordered (sample, output).

    Meant for tests and small problems; training uses
    :class:`~phantom_ctrl.learning.least_squares.NetLeastSquares`.

    Returns:
        Array of shape ``(n_samples * n_out, n_params)``.
    """
    w2b = layout.unpack(w)[1]
    h = hidden(layout, w, xs)
    z, b, d = np.hstack([xs, np.ones((xs.shape[0], 1))]), _out_features(layout, xs, h), 1 - h**2
    n, n_out = xs.shape[0], layout.n_out
    jac = np.zeros((n, n_out, layout.n_params))
    for k in range(n_out):
        dy_dhidden = (w2b[k, : layout.n_hidden] * d)[:, :, None] * z[:, None, :]
        jac[:, k, : layout.n_hidden_params] = dy_dhidden.reshape(n, -1)
        start = layout.n_hidden_params + k * layout.n_out_cols
        jac[:, k, start : start + layout.n_out_cols] = b
        jac[:, k, :] *= -gain[k]
    return jac.reshape(n * n_out, layout.n_params)
