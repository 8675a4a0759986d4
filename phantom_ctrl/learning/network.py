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
``[d (x) z, h, 1, x~]`` per chunk of samples (see :func:`normal_equations`).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "TanhNetwork",
    "network_step",
    "network_std_step",
    "std_work_size",
    "NetLayout",
    "initnw",
    "hidden",
    "output",
    "forward",
    "errors",
    "jacobian",
    "normal_equations",
]

FloatArray = NDArray[np.float64]
_CHUNK_ROWS = 8192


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


@njit(cache=True, _nrt=False)
def network_step(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset, xin, xs,
                 h, out):  # pragma: no cover - compiled
    """One sample of the fitted network into ``out`` (the :class:`TanhNetwork` formula).

    x~ = (x − c_x)/g_x (0 where g_x = 0), h = tanh(W1 x~ + b1), y = g_y (W2 h + b2 [+ W_d x~])
    + c_y; xs (n_in,), h (H,) are scratch.
    """
    n_in = W1.shape[1]
    for c in range(n_in):
        xs[c] = 0.0 if x_gain[c] == 0.0 else (xin[c] - x_offset[c]) / x_gain[c]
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
def network_std_step(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset,
                     Sigma, noise_var, xin, xs, h, work, out, std):  # pragma: no cover - compiled
    """One sample's prediction into ``out`` and its predictive std into ``std`` [target units].

    The evidence framework's Laplace approximation (MacKay 1992; docs/algorithms.md,
    "Predictive std of the Bayesian network"): var_o = σ²_o + g_oᵀ Σ g_o, with Σ = A⁻¹ the
    weight-posterior covariance (packed order of :class:`NetLayout`) and g_o = ∂y_o/∂w the
    output's Jacobian row in target units: g_y[o] a_j z_c on the hidden weights
    (a_j = W2[o, j] (1 − h_j²), z = [x~, 1]) and g_y[o] b on output o's own block
    (b = [h, 1 (, x~)]), zero elsewhere. The hidden-hidden part is shared by the outputs
    through K[j, k] = Σ_cc' z_c Σ[(j, c), (k, c')] z_c', so a sample costs about
    (H (n_in + 1))² / 2 + n_out H (n_in + 1)(H + 1) multiply-adds instead of n_out n_params².
    ``noise_var`` (n_out,) holds σ²_o; ``work`` (:func:`std_work_size`) is scratch. A
    constant output (g_y = 0) has std 0.
    """
    network_step(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset, xin, xs,
                 h, out)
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


@njit(cache=True)
def _predict_std_batch(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset,
                       Sigma, noise_var, X):  # pragma: no cover - compiled
    out, std = np.empty((X.shape[0], W2.shape[0])), np.empty((X.shape[0], W2.shape[0]))
    xs, h = np.empty(W1.shape[1]), np.empty(W1.shape[0])
    n_h, n_in = W1.shape[0], W1.shape[1]
    work = np.empty(n_h * (n_h + 1) + n_in + 1 + n_h + 1 + (n_in if direct else 0))
    for k in range(X.shape[0]):
        network_std_step(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset,
                         Sigma, noise_var, X[k], xs, h, work, out[k], std[k])
    return out, std


@njit(cache=True)
def _predict_batch(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset,
                   X):  # pragma: no cover - compiled
    out = np.empty((X.shape[0], W2.shape[0]))
    xs, h = np.empty(W1.shape[1]), np.empty(W1.shape[0])
    for k in range(X.shape[0]):
        network_step(x_offset, x_gain, W1, b1, W2, b2, direct, W_direct, y_gain, y_offset, X[k],
                     xs, h, out[k])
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

    @classmethod
    def from_packed(cls, layout: NetLayout, w: FloatArray, x_map: Any, y_map: Any) -> TanhNetwork:
        """Unpack the parameter vector ``w`` of ``layout`` with the fitted maps."""
        w1b, w2b = layout.unpack(w)
        n_h = layout.n_hidden
        direct = w2b[:, n_h + 1 :] if layout.direct else None
        return cls(x_map.offset, x_map.gain, w1b[:, :-1], w1b[:, -1], w2b[:, :n_h],
                   w2b[:, n_h], direct, y_map.gain, y_map.offset)

    def step_arguments(self) -> tuple:
        """The parameters as :func:`network_step` takes them (contiguous float arrays)."""
        c = np.ascontiguousarray
        direct = self.W_direct is not None
        Wd = c(self.W_direct) if direct else np.zeros((self.W2.shape[0], self.W1.shape[1]))
        return (c(self.x_offset, dtype=float), c(self.x_gain, dtype=float), c(self.W1), c(self.b1),
                c(self.W2), c(self.b2), direct, Wd, c(self.y_gain, dtype=float),
                c(self.y_offset, dtype=float))

    def predict(self, X: FloatArray) -> FloatArray:
        """Outputs (N, n_out) in target units for inputs X (N, n_in), compiled."""
        return _predict_batch(*self.step_arguments(), np.ascontiguousarray(X, dtype=float))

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
        return _predict_std_batch(*self.step_arguments(), c(Sigma, dtype=float),
                                  c(noise_var, dtype=float), c(X, dtype=float))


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

    Meant for tests and small problems; training uses :func:`normal_equations`.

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


def normal_equations(
    layout: NetLayout, w: FloatArray, xs: FloatArray, t: FloatArray, gain: FloatArray,
    offset: FloatArray, h: FloatArray | None = None, chunk_rows: int = _CHUNK_ROWS,
    n_jobs: int = 1,
) -> tuple[FloatArray, FloatArray, float]:
    """Accumulate ``J^T J``, ``J^T e`` and ``E_D = sum(e^2)`` over chunks of samples.

    Uses the structure of the one-hidden-layer Jacobian: with ``d = 1 - h^2``, ``z = [x~, 1]``,
    ``v = d (x) z`` and ``b = [h, 1, x~]``, all blocks of ``J^T J`` follow from the Gram
    matrix ``S`` of ``[v, b]`` and ``P = W2^T diag(g^2) W2``. Memory is ``O(chunk_rows n)``
    beyond the inputs. With ``n_jobs > 1`` contiguous blocks of rows go to threads and the
    partial sums are added in a fixed order, so results do not depend on thread timing.

    Args:
        layout: Network sizes.
        w: Packed parameters.
        xs: Scaled inputs, shape ``(n_samples, n_in)``.
        t: Targets in target units, shape ``(n_samples, n_out)``.
        gain: Reverse-mapminmax gain per output.
        offset: Reverse-mapminmax offset per output.
        h: Hidden activations at ``w`` if already known (saves one pass).
        chunk_rows: Samples per chunk.
        n_jobs: Number of threads.

    Returns:
        ``(JtJ, Jte, E_D)`` with ``J = de/dw``.
    """
    h = hidden(layout, w, xs) if h is None else h
    n = xs.shape[0]
    n_blocks = max(1, min(n_jobs, -(-n // chunk_rows)))
    edges = np.linspace(0, n, n_blocks + 1).astype(int)

    def block(i: int) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        rows = slice(edges[i], edges[i + 1])
        return _accumulate(layout, w, xs[rows], t[rows], gain, offset, h[rows], chunk_rows)

    if n_blocks == 1:
        parts = [block(0)]
    else:
        with ThreadPoolExecutor(max_workers=n_blocks) as pool:
            parts = list(pool.map(block, range(n_blocks)))
    gram, r_hidden, r_out, sse = parts[0]
    for part in parts[1:]:
        gram, r_hidden, r_out, sse = gram + part[0], r_hidden + part[1], r_out + part[2], \
            sse + part[3]
    jte = -np.concatenate([r_hidden.ravel(), r_out.ravel()])
    return _assemble_jtj(layout, layout.unpack(w)[1], gram, gain), jte, sse


def _accumulate(
    layout: NetLayout, w: FloatArray, xs: FloatArray, t: FloatArray, gain: FloatArray,
    offset: FloatArray, h: FloatArray, chunk_rows: int,
) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """Sums over ``xs`` of the Gram matrix of ``[v, b]``, ``g e W2 d z^T``, ``g e b^T``, ``e^2``."""
    w2b = layout.unpack(w)[1]
    n_h, nz, nh, nb = layout.n_hidden, layout.n_in + 1, layout.n_hidden_params, layout.n_out_cols
    gram, r_hidden, r_out, sse = np.zeros((nh + nb,) * 2), np.zeros((n_h, nz)), 0 * w2b, 0.0
    u = np.empty((min(chunk_rows, xs.shape[0]), nh + nb))
    for start in range(0, xs.shape[0], chunk_rows):
        hc, xc = h[start : start + chunk_rows], xs[start : start + chunk_rows]
        uc = u[: hc.shape[0]]
        b = uc[:, nh:]  # output-layer features [h, 1, x~]
        b[:, :n_h], b[:, n_h] = hc, 1.0
        if layout.direct:
            b[:, n_h + 1 :] = xc
        d = 1.0 - hc**2
        e = t[start : start + chunk_rows] - ((b @ w2b.T) * gain + offset)
        sse += float(np.einsum("ij,ij->", e, e))
        z = np.hstack([xc, np.ones((hc.shape[0], 1))])
        np.multiply(d[:, :, None], z[:, None, :], out=uc[:, :nh].reshape(-1, n_h, nz))
        gram += uc.T @ uc
        eg = e * gain
        r_hidden += ((eg @ w2b[:, :n_h]) * d).T @ z
        r_out += eg.T @ b
    return gram, r_hidden, r_out, sse


def _assemble_jtj(
    layout: NetLayout, w2b: FloatArray, gram: FloatArray, gain: FloatArray
) -> FloatArray:
    """Build ``J^T J`` from the feature Gram matrix (see :func:`normal_equations`)."""
    nh, nz, g2 = layout.n_hidden_params, layout.n_in + 1, gain**2
    w2 = w2b[:, : layout.n_hidden]
    s_vv, s_vb, s_bb = gram[:nh, :nh], gram[:nh, nh:], gram[nh:, nh:]
    mixing = w2.T @ (g2[:, None] * w2)
    jtj = np.empty((layout.n_params, layout.n_params))
    jtj[:nh, :nh] = np.kron(mixing, np.ones((nz, nz))) * s_vv
    cross = np.hstack([(g2[k] * np.repeat(w2[k], nz))[:, None] * s_vb for k in range(layout.n_out)])
    jtj[:nh, nh:] = cross
    jtj[nh:, :nh] = cross.T
    jtj[nh:, nh:] = np.kron(np.diag(g2), s_bb)
    return jtj
