"""The least-squares problem of a one-hidden-layer network on one data set, for trainbr.

:func:`~phantom_ctrl.learning.trainbr.train_br` asks for two things (docs/algorithms.md §4):
``E_D`` at every trial step and the normal equations ``(J^T J, J^T e, E_D)`` at every accepted
one. :class:`NetLeastSquares` answers both over contiguous blocks of rows, one thread per block,
with every buffer allocated once per fit:

- :meth:`NetLeastSquares.sse` runs the forward pass ``h = tanh(W1 x~ + b1)``, ``e = t - (g y~
  + c)`` and its sum of squares in one compiled pass over the rows, into row buffers it keeps;
- :meth:`NetLeastSquares.normal_equations` at the same weights (the accepted step is always
  the last one evaluated) reuses ``h`` and ``e``, so nothing of the forward pass is evaluated
  again, and builds, one chunk of rows at a time (a compiled pass), the Jacobian features
  ``u = [d (x) z, h, 1, x~]`` with the scaled errors ``g e`` beside them, for the one product
  that matters: the Gram matrix of ``[u, g e]`` (one BLAS GEMM), whose last columns are
  ``u^T (g e)``, from which ``J^T e`` follows without another pass.

An epoch then costs one Gram matrix plus one forward pass per trial step (about two trial
steps per epoch: LM's damping goes down after an accepted step and up after a rejected one,
and most rejected steps are near misses, so they cannot be cut short). The sums run in
another order than the plain formulas (:func:`~phantom_ctrl.learning.network.hidden`,
``output``; ``tanh`` as ``(1 - exp(-2|a|)) / (1 + exp(-2|a|))``, within 3e-16 of NumPy's):
the trained weights agree with them to round-off (the tests hold them to stored values).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import TracebackType
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.jit import njit
from phantom_ctrl.learning.network import NetLayout

__all__ = ["NetLeastSquares", "normal_equations"]

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")
_CHUNK_ROWS = 8192


@dataclass(frozen=True)
class _Block:
    """One contiguous block of rows: views of the data and the scratch its thread reuses.

    Row arrays are views into the problem's own arrays (``h``, ``e`` are the forward pass the
    block writes); the chunk array ``u`` holds ``chunk_rows`` rows, rewritten every chunk.
    """

    xs: FloatArray  # (rows, n_in) scaled inputs
    z: FloatArray  # (rows, n_in + 1) [x~, 1]
    t: FloatArray  # (rows, n_out) targets [target units]
    h: FloatArray  # (rows, H) hidden activations (written by the forward pass)
    e: FloatArray  # (rows, n_out) errors [target units] (written by the forward pass)
    u: FloatArray  # (chunk, n_u + n_out) Jacobian features [v, b] and g e
    gram_chunk: FloatArray  # (n_u + n_out, n_u + n_out)
    gram: FloatArray  # (n_u + n_out, n_u + n_out) sums over the block


def _make_block(
    layout: NetLayout, xs: FloatArray, z: FloatArray, t: FloatArray, h: FloatArray,
    e: FloatArray, chunk_rows: int,
) -> _Block:
    n_rows = xs.shape[0]
    n_ext = layout.n_hidden_params + layout.n_out_cols + layout.n_out
    return _Block(xs=xs, z=z, t=t, h=h, e=e, u=np.empty((min(chunk_rows, n_rows), n_ext)),
                  gram_chunk=np.empty((n_ext, n_ext)), gram=np.empty((n_ext, n_ext)))


@njit(cache=True, nogil=True, _nrt=False, inline="always")
def _tanh(a):  # pragma: no cover - compiled
    """``tanh(a)`` from one ``exp`` (half the time of NumPy's ``tanh``; within 3e-16 of it)."""
    r = math.exp(-2.0 * abs(a))
    t = (1.0 - r) / (1.0 + r)
    return t if a >= 0.0 else -t


@njit(cache=True, nogil=True, _nrt=False)
def _forward_rows(data, net, scale, out, a):  # pragma: no cover - compiled
    """``h = tanh(W1 x~ + b1)``, ``e = t - (g (W2 h + b2 [+ W21 x~]) + c)``; returns ``sum e^2``.

    ``data`` = (x~, t) of the rows, ``net`` = (w1b, w2b, direct) with ``w1b = [W1 | b1]``,
    ``w2b = [W2 | b2 | W21]`` (:meth:`NetLayout.unpack`), ``scale`` = (g, c) the output map,
    ``out`` = (h, e) written; ``a`` is scratch of H values.
    """
    (xs, t), (w1b, w2b, direct), (gain, offset), (h, e) = data, net, scale, out
    n_in, n_h, n_out = xs.shape[1], h.shape[1], e.shape[1]
    sse = 0.0
    for r in range(xs.shape[0]):
        for j in range(n_h):
            a[j] = w1b[j, n_in]
        for i in range(n_in):
            xi = xs[r, i]
            for j in range(n_h):
                a[j] += w1b[j, i] * xi
        for j in range(n_h):
            h[r, j] = _tanh(a[j])
        for k in range(n_out):
            y = w2b[k, n_h]
            for j in range(n_h):
                y += w2b[k, j] * h[r, j]
            if direct:
                for i in range(n_in):
                    y += w2b[k, n_h + 1 + i] * xs[r, i]
            ek = t[r, k] - (gain[k] * y + offset[k])
            e[r, k] = ek
            sse += ek * ek
    return sse


def _forward(w: FloatArray, layout: NetLayout, gain: FloatArray, offset: FloatArray,
             blk: _Block) -> float:
    """The forward pass at the packed weights ``w`` into the block; its ``sum(e^2)``."""
    w1b, w2b = layout.unpack(w)
    return float(_forward_rows((blk.xs, blk.t), (w1b, w2b, layout.direct), (gain, offset),
                               (blk.h, blk.e), np.empty(layout.n_hidden)))


@njit(cache=True, nogil=True, _nrt=False)
def _fill_features(h, z, e, gain, direct, u):  # pragma: no cover - compiled
    """The Jacobian features ``u = [d (x) z, h, 1, x~]`` and ``g e`` beside them, row by row.

    ``d = 1 - h^2``; one pass over the rows instead of broadcast products into strided views.
    """
    n_h, nz, n_out = h.shape[1], z.shape[1], e.shape[1]
    nh = n_h * nz
    n_u = u.shape[1] - n_out
    for r in range(h.shape[0]):
        for j in range(n_h):
            hj = h[r, j]
            dj = 1.0 - hj * hj
            u[r, nh + j] = hj
            for c in range(nz):
                u[r, j * nz + c] = dj * z[r, c]
        u[r, nh + n_h] = 1.0
        if direct:
            for c in range(nz - 1):
                u[r, nh + n_h + 1 + c] = z[r, c]
        for k in range(n_out):
            u[r, n_u + k] = gain[k] * e[r, k]


def _accumulate(layout: NetLayout, gain: FloatArray, blk: _Block) -> None:
    """The block's sum of the Gram matrix of ``[u, g e]`` into ``blk.gram``, chunk by chunk."""
    chunk, n_rows = blk.u.shape[0], blk.h.shape[0]
    gram = blk.gram
    gram[:] = 0.0
    for start in range(0, n_rows, chunk):
        rows = slice(start, start + chunk)
        uc = blk.u[: blk.z[rows].shape[0]]
        _fill_features(blk.h[rows], blk.z[rows], blk.e[rows], gain, layout.direct, uc)
        gram += np.matmul(uc.T, uc, out=blk.gram_chunk)


class NetLeastSquares:
    """``E_D`` and the normal equations of one network on one scaled data set.

    Implements :class:`~phantom_ctrl.learning.trainbr.LeastSquaresProblem`. The rows are cut
    into ``min(n_jobs, ceil(N / chunk_rows))`` contiguous blocks, each summed by its own thread
    (the calling thread takes the first) in chunks of ``chunk_rows`` rows; partial sums are
    added in block order, so results do not depend on thread timing. Use it as a context
    manager (the worker threads live until it closes) and with BLAS limited to one thread.

    Args:
        layout: Network sizes.
        xs: Scaled inputs, shape ``(N, n_in)``.
        t: Targets in target units, shape ``(N, n_out)``.
        gain: Reverse-mapminmax gain per output ``g``.
        offset: Reverse-mapminmax offset per output ``c`` [target units].
        n_jobs: Number of threads (blocks of rows).
        chunk_rows: Rows per chunk of the Jacobian features (memory ``O(chunk_rows n)``).

    Raises:
        ShapeError: On inconsistent shapes.
    """

    def __init__(
        self, layout: NetLayout, xs: FloatArray, t: FloatArray, gain: FloatArray,
        offset: FloatArray, n_jobs: int = 1, chunk_rows: int = _CHUNK_ROWS,
    ):
        self.layout = layout
        self.xs = np.ascontiguousarray(xs, dtype=float)
        self.t = np.ascontiguousarray(t, dtype=float)
        self.gain = np.array(gain, dtype=float)
        self.offset = np.array(offset, dtype=float)
        n = self.xs.shape[0]
        if self.xs.shape != (n, layout.n_in) or self.t.shape != (n, layout.n_out) or n == 0:
            raise ShapeError(f"need xs (N, {layout.n_in}) and t (N, {layout.n_out}) with N > 0, "
                             f"got {self.xs.shape} and {self.t.shape}")
        if chunk_rows < 1 or n_jobs < 1:
            raise ShapeError(f"chunk_rows and n_jobs must be >= 1, got {chunk_rows}, {n_jobs}")
        self._h = np.empty((n, layout.n_hidden))
        self._e = np.empty((n, layout.n_out))
        z = np.hstack([self.xs, np.ones((n, 1))])
        n_blocks = max(1, min(n_jobs, -(-n // chunk_rows)))
        edges = np.linspace(0, n, n_blocks + 1).astype(int)
        self._blocks = [
            _make_block(layout, self.xs[a:b], z[a:b], self.t[a:b], self._h[a:b], self._e[a:b],
                        chunk_rows)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
        self._pool = ThreadPoolExecutor(n_blocks - 1) if n_blocks > 1 else None
        self._w_forward: FloatArray | None = None  # weights of h and e
        self._w_gram: FloatArray | None = None  # weights of the blocks' Gram sums
        self._sse = 0.0
        self._gram_sum = np.empty((0, 0))

    def __enter__(self) -> NetLeastSquares:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Stop the worker threads (the problem can still be evaluated, single-threaded)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def _map(self, fn: Callable[..., _T], *args: Any) -> list[_T]:
        """``fn(*args, block)`` for every block, the first on the calling thread; in order."""
        blocks = self._blocks
        if self._pool is None:
            return [fn(*args, blk) for blk in blocks]
        futures = [self._pool.submit(fn, *args, blk) for blk in blocks[1:]]
        first = fn(*args, blocks[0])
        return [first] + [f.result() for f in futures]

    def sse(self, w: FloatArray) -> float:
        """Sum of squared errors ``E_D`` [target-unit^2] at ``w``; keeps its forward pass."""
        if self._w_forward is None or not np.array_equal(self._w_forward, w):
            self._w_forward, self._w_gram = None, None  # (h, e hold no weights' pass meanwhile)
            parts = self._map(_forward, w, self.layout, self.gain, self.offset)
            self._sse = sum(parts[1:], parts[0])
            self._w_forward = np.array(w, dtype=float)
        return self._sse

    def normal_equations(self, w: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """``(J^T J, J^T e, E_D)`` at ``w`` with ``J = de/dw`` (new arrays)."""
        gram = self._gram(w)
        layout = self.layout
        nv, n_u = layout.n_hidden_params, layout.n_hidden_params + layout.n_out_cols
        ue = gram[:n_u, n_u:]  # sum u (g e)^T, (n_u, n_out)
        w2 = layout.unpack(np.asarray(w, dtype=float))[1][:, : layout.n_hidden]
        # e = t - y: J^T e of the hidden layer is -sum (g e W2)_j d_j z, of the output -sum g e b
        r_hidden = np.einsum("jck,kj->jc", ue[:nv].reshape(layout.n_hidden, -1, layout.n_out), w2)
        jte = -np.concatenate([r_hidden.ravel(), ue[nv:].T.ravel()])
        return self.jtj(w), jte, self._sse

    def jtj(self, w: FloatArray, gain: FloatArray | None = None) -> FloatArray:
        """``J^T J`` at ``w``, with the output gains ``gain`` instead of the problem's if given.

        The Gram sums of ``u`` do not depend on the gains, so a second call at the same
        weights (the posterior's per-output weighting) costs no pass over the rows.
        """
        n_u = self.layout.n_hidden_params + self.layout.n_out_cols
        gram = self._gram(w)[:n_u, :n_u]
        g = self.gain if gain is None else np.asarray(gain, dtype=float)
        w2 = self.layout.unpack(np.asarray(w, dtype=float))[1][:, : self.layout.n_hidden]
        return _assemble_jtj(self.layout, w2, gram, g)

    def _gram(self, w: FloatArray) -> FloatArray:
        """The Gram matrix of ``[u, g e]`` at ``w`` (summed over the blocks, kept)."""
        if self._w_gram is None or not np.array_equal(self._w_gram, w):
            self.sse(w)  # the forward pass, unless it is at w already
            self._map(_accumulate, self.layout, self.gain)
            gram = self._blocks[0].gram.copy()
            for blk in self._blocks[1:]:
                gram += blk.gram
            self._gram_sum, self._w_gram = gram, self._w_forward
        return self._gram_sum


def _assemble_jtj(layout: NetLayout, w2: FloatArray, gram: FloatArray, gain: FloatArray
                  ) -> FloatArray:
    """Build ``J^T J`` from the Gram matrix ``S`` of ``[v, b]`` and ``P = W2^T diag(g^2) W2``.

    With ``v = d (x) z``: ``J_hh = (P (x) 1) * S_vv``, ``J_ho = g_k^2 (W2[k] (x) 1) * S_vb`` per
    output ``k``, ``J_oo = diag(g^2) (x) S_bb``.
    """
    nh, nz, g2 = layout.n_hidden_params, layout.n_in + 1, gain**2
    s_vv, s_vb, s_bb = gram[:nh, :nh], gram[:nh, nh:], gram[nh:, nh:]
    mixing = w2.T @ (g2[:, None] * w2)
    jtj = np.empty((layout.n_params, layout.n_params))
    jtj[:nh, :nh] = np.kron(mixing, np.ones((nz, nz))) * s_vv
    cross = np.hstack([(g2[k] * np.repeat(w2[k], nz))[:, None] * s_vb for k in range(layout.n_out)])
    jtj[:nh, nh:] = cross
    jtj[nh:, :nh] = cross.T
    jtj[nh:, nh:] = np.kron(np.diag(g2), s_bb)
    return jtj


def normal_equations(
    layout: NetLayout, w: FloatArray, xs: FloatArray, t: FloatArray, gain: FloatArray,
    offset: FloatArray, chunk_rows: int = _CHUNK_ROWS, n_jobs: int = 1,
) -> tuple[FloatArray, FloatArray, float]:
    """One-off ``(J^T J, J^T e, E_D)`` at ``w`` (see :class:`NetLeastSquares`).

    Args:
        layout: Network sizes.
        w: Packed parameters.
        xs: Scaled inputs, shape ``(N, n_in)``.
        t: Targets in target units, shape ``(N, n_out)``.
        gain: Reverse-mapminmax gain per output.
        offset: Reverse-mapminmax offset per output.
        chunk_rows: Samples per chunk.
        n_jobs: Number of threads.

    Returns:
        ``(JtJ, Jte, E_D)`` with ``J = de/dw``.
    """
    with NetLeastSquares(layout, xs, t, gain, offset, n_jobs, chunk_rows) as problem:
        return problem.normal_equations(w)
