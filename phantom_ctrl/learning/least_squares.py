"""The least-squares problem of a one-hidden-layer network on one data set, for trainbr.

:func:`~phantom_ctrl.learning.trainbr.train_br` asks for two things (docs/algorithms.md §4):
``E_D`` at every trial step and the normal equations ``(J^T J, J^T e, E_D)`` at every accepted
one. :class:`NetLeastSquares` answers both over contiguous blocks of rows, one thread per block,
with every buffer allocated once per fit:

- :meth:`NetLeastSquares.sse` runs the forward pass ``h = tanh(W1 x~ + b1)``, ``e = t - (g y~
  + c)`` into row buffers it keeps;
- :meth:`NetLeastSquares.normal_equations` at the same weights (the accepted step is always
  the last one evaluated) reuses ``h``, so the tanh is not evaluated again, and builds the
  Jacobian features ``u = [d (x) z, h, 1, x~]`` in place, one chunk at a time (a compiled
  pass), for the one product that matters, the Gram matrix ``u^T u`` (BLAS ``syrk``).

An epoch then costs about one Gram matrix plus one tanh of ``N x H`` per trial step (about
two per epoch). The arithmetic is that of the plain formulas
(:func:`~phantom_ctrl.learning.network.hidden`, ``output``) operation by operation, including
the output layer's errors recomputed per chunk from ``b = [h, 1, x~]``, and chunks and blocks
fall where the earlier one-shot implementation put them, so the trained weights are the same
to the bit (the tests hold them to stored values).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from types import TracebackType
from typing import Any, TypeVar

import numpy as np
from numba import njit
from numpy.typing import NDArray

from phantom_ctrl.errors import ShapeError
from phantom_ctrl.learning.network import NetLayout

__all__ = ["NetLeastSquares", "normal_equations"]

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")
_CHUNK_ROWS = 8192


@dataclass(frozen=True)
class _Weights:
    """Views of the packed parameters in the shapes the products take."""

    W1: FloatArray  # (H, n_in)
    b1: FloatArray  # (H,)
    W2: FloatArray  # (n_out, H)
    b2: FloatArray  # (n_out,)
    W2b: FloatArray  # (n_out, n_out_cols): [W2 | b2 | W21]
    W_direct: FloatArray | None  # (n_out, n_in), cascade net only

    @classmethod
    def of(cls, layout: NetLayout, w: FloatArray) -> _Weights:
        w1b, w2b = layout.unpack(w)
        n_h = layout.n_hidden
        direct = w2b[:, n_h + 1 :] if layout.direct else None
        return cls(w1b[:, :-1], w1b[:, -1], w2b[:, :n_h], w2b[:, n_h], w2b, direct)


@dataclass(frozen=True)
class _Block:
    """One contiguous block of rows: views of the data and the scratch its thread reuses.

    Row arrays are views into the problem's own arrays (``h``, ``e`` are the forward pass the
    block writes); the chunk arrays hold ``chunk_rows`` rows and are rewritten every chunk.
    """

    xs: FloatArray  # (rows, n_in) scaled inputs
    z: FloatArray  # (rows, n_in + 1) [x~, 1]
    t: FloatArray  # (rows, n_out) targets [target units]
    h: FloatArray  # (rows, H) hidden activations (written by the forward pass)
    e: FloatArray  # (rows, n_out) errors [target units] (written by the forward pass)
    y: FloatArray  # (rows, n_out) forward-pass output
    y_direct: FloatArray  # (rows, n_out) direct-connection term (cascade net)
    u: FloatArray  # (chunk, n_hidden_params + n_out_cols) Jacobian features [v, b]
    d: FloatArray  # (chunk, H) 1 - h^2
    e_chunk: FloatArray  # (chunk, n_out) errors of the normal equations
    eg: FloatArray  # (chunk, n_out) g * e
    q: FloatArray  # (chunk, H) (g e W2) * d
    gram_chunk: FloatArray  # (n_u, n_u)
    r_hidden_chunk: FloatArray  # (H, n_in + 1)
    r_out_chunk: FloatArray  # (n_out, n_out_cols)
    gram: FloatArray  # (n_u, n_u) sums over the block
    r_hidden: FloatArray  # (H, n_in + 1)
    r_out: FloatArray  # (n_out, n_out_cols)


def _make_block(
    layout: NetLayout, xs: FloatArray, z: FloatArray, t: FloatArray, h: FloatArray,
    e: FloatArray, chunk_rows: int,
) -> _Block:
    n_rows, n_out, n_h = xs.shape[0], layout.n_out, layout.n_hidden
    nz, nb = layout.n_in + 1, layout.n_out_cols
    n_u, chunk = layout.n_hidden_params + nb, min(chunk_rows, n_rows)
    return _Block(
        xs=xs, z=z, t=t, h=h, e=e, y=np.empty((n_rows, n_out)),
        y_direct=np.empty((n_rows, n_out) if layout.direct else (0, n_out)),
        u=np.empty((chunk, n_u)),
        d=np.empty((chunk, n_h)), e_chunk=np.empty((chunk, n_out)), eg=np.empty((chunk, n_out)),
        q=np.empty((chunk, n_h)), gram_chunk=np.empty((n_u, n_u)),
        r_hidden_chunk=np.empty((n_h, nz)), r_out_chunk=np.empty((n_out, nb)),
        gram=np.empty((n_u, n_u)), r_hidden=np.empty((n_h, nz)), r_out=np.empty((n_out, nb)),
    )


def _forward(weights: _Weights, gain: FloatArray, offset: FloatArray, blk: _Block) -> None:
    """``h = tanh(W1 x~ + b1)`` and ``e = t - (g (W2 h + b2 [+ W21 x~]) + c)`` into the block."""
    h, y = blk.h, blk.y
    np.matmul(blk.xs, weights.W1.T, out=h)
    h += weights.b1
    np.tanh(h, out=h)
    np.matmul(h, weights.W2.T, out=y)
    y += weights.b2
    if weights.W_direct is not None:
        y += np.matmul(blk.xs, weights.W_direct.T, out=blk.y_direct)
    y *= gain
    y += offset
    np.subtract(blk.t, y, out=blk.e)


@njit(cache=True, nogil=True, _nrt=False)
def _fill_features(h, z, direct, u, d):  # pragma: no cover - compiled
    """``d = 1 - h^2`` and the Jacobian features ``u = [d (x) z, h, 1, x~]``, row by row.

    One pass over the rows instead of a broadcast product into a strided view; each entry is
    the same single rounding as ``1.0 - h**2`` and ``d[:, :, None] * z[:, None, :]``.
    """
    n_h, nz = h.shape[1], z.shape[1]
    nh = n_h * nz
    for r in range(h.shape[0]):
        for j in range(n_h):
            hj = h[r, j]
            dj = 1.0 - hj * hj
            d[r, j] = dj
            u[r, nh + j] = hj
            for c in range(nz):
                u[r, j * nz + c] = dj * z[r, c]
        u[r, nh + n_h] = 1.0
        if direct:
            for c in range(nz - 1):
                u[r, nh + n_h + 1 + c] = z[r, c]


def _accumulate(
    layout: NetLayout, weights: _Weights, gain: FloatArray, offset: FloatArray, blk: _Block,
) -> float:
    """Sums over the block of the Gram matrix of ``u = [v, b]``, ``g e W2 d z^T``, ``g e b^T``.

    Into ``blk.gram``, ``blk.r_hidden``, ``blk.r_out``; returns the block's ``sum(e^2)``.
    """
    nh = layout.n_hidden_params
    chunk, n_rows = blk.u.shape[0], blk.h.shape[0]
    gram, r_hidden, r_out = blk.gram, blk.r_hidden, blk.r_out
    gram[:], r_hidden[:], r_out[:] = 0.0, 0.0, 0.0
    sse = 0.0
    for start in range(0, n_rows, chunk):
        rows = slice(start, start + chunk)
        zc = blk.z[rows]
        m = zc.shape[0]
        uc, d, e, eg, q = blk.u[:m], blk.d[:m], blk.e_chunk[:m], blk.eg[:m], blk.q[:m]
        _fill_features(blk.h[rows], zc, layout.direct, uc, d)
        b = uc[:, nh:]  # output-layer features [h, 1, x~]
        np.matmul(b, weights.W2b.T, out=e)
        e *= gain
        e += offset
        np.subtract(blk.t[rows], e, out=e)
        sse += float(np.einsum("ij,ij->", e, e))
        gram += np.matmul(uc.T, uc, out=blk.gram_chunk)
        np.multiply(e, gain, out=eg)
        np.matmul(eg, weights.W2, out=q)
        q *= d
        r_hidden += np.matmul(q.T, zc, out=blk.r_hidden_chunk)
        r_out += np.matmul(eg.T, b, out=blk.r_out_chunk)
    return sse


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
        self._sse = self._gram_sse = 0.0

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
            self._map(_forward, _Weights.of(self.layout, w), self.gain, self.offset)
            self._w_forward, self._w_gram = np.array(w, dtype=float), None
            self._sse = float(np.einsum("ij,ij->", self._e, self._e))
        return self._sse

    def normal_equations(self, w: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """``(J^T J, J^T e, E_D)`` at ``w`` with ``J = de/dw`` (new arrays)."""
        sse = self._gram(w)
        blocks = self._blocks
        r_hidden, r_out = blocks[0].r_hidden, blocks[0].r_out
        for blk in blocks[1:]:
            r_hidden, r_out = r_hidden + blk.r_hidden, r_out + blk.r_out
        jte = -np.concatenate([r_hidden.ravel(), r_out.ravel()])
        return self.jtj(w), jte, sse

    def jtj(self, w: FloatArray, gain: FloatArray | None = None) -> FloatArray:
        """``J^T J`` at ``w``, with the output gains ``gain`` instead of the problem's if given.

        The Gram sums do not depend on the gains, so a second call at the same weights (the
        posterior's per-output weighting) costs no pass over the rows.
        """
        self._gram(w)
        gram = self._blocks[0].gram
        for blk in self._blocks[1:]:
            gram = gram + blk.gram
        g = self.gain if gain is None else np.asarray(gain, dtype=float)
        return _assemble_jtj(self.layout, _Weights.of(self.layout, w).W2, gram, g)

    def _gram(self, w: FloatArray) -> float:
        """Fill the blocks' sums at ``w`` unless they hold them; ``E_D`` of those sums."""
        if self._w_gram is None or not np.array_equal(self._w_gram, w):
            self.sse(w)  # the forward pass, unless it is at w already
            parts = self._map(_accumulate, self.layout, _Weights.of(self.layout, w), self.gain,
                              self.offset)
            self._gram_sse = sum(parts[1:], parts[0])
            self._w_gram = self._w_forward
        return self._gram_sse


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
