"""The least-squares problem of a one-hidden-layer network on one data set, for trainbr.

:func:`~phantom_ctrl.learning.trainbr.train_br` asks for two things (docs/algorithms.md §4):
``E_D`` at every trial step and the normal equations ``(J^T J, J^T e, E_D)`` at every accepted
one. :class:`NetLeastSquares` answers both over contiguous blocks of rows, one thread per block,
with every buffer allocated once per fit. The rows are stored feature-major (one array row per
feature, one column per data row), so that every compiled loop runs over many data rows at once
and LLVM vectorises it:

- :meth:`NetLeastSquares.sse` runs the forward pass ``h = tanh(W1 x~ + b1)``, ``e = t - (g y~
  + c)`` and its sum of squares in one compiled pass, a tile of rows at a time, into buffers it
  keeps; ``tanh`` from an exponential written out in arithmetic (:func:`_tanh_into`), since a
  call of libm's ``exp`` per element keeps a loop scalar (that call was most of the pass);
- :meth:`NetLeastSquares.normal_equations` at the same weights (the accepted step is always
  the last one evaluated) reuses ``h`` and ``e``, so nothing of the forward pass is evaluated
  again, and builds, one chunk of rows at a time (a compiled pass), the Jacobian features
  ``u = [d (x) z, h, 1, x~]`` with the scaled errors ``g e`` below them, for the one product
  that matters: the Gram matrix of ``[u; g e]`` (BLAS ``syrk``), whose last columns are
  ``u^T (g e)``, from which ``J^T e`` follows without another pass.

An epoch then costs one Gram matrix plus one forward pass per trial step (about two trial
steps per epoch: LM's damping goes down after an accepted step and up after a rejected one,
and most rejected steps are near misses, so they cannot be cut short). The Gram matrix's
``d (x) z`` block could be summed from its unique products (``d_j d_j'`` times ``z_c z_c'``,
fewer multiply-adds), but as three narrow products BLAS runs them at a lower rate than
``syrk`` and the features cost twice the writes: measured with ``benchmarks/bench_training.py``,
no faster, so not done. The
Gram sums run in another order than the plain formulas
(:func:`~phantom_ctrl.learning.network.hidden`, ``output``; the forward pass's sums run in
their order), and ``tanh`` is within 3e-16 of NumPy's: the trained weights agree with them to
round-off (the tests hold them to stored values).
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
_CHUNK_ROWS = 2048  # rows per chunk of the Gram sums' features
_TILE_ROWS = 256  # rows per tile of the forward pass (its scratch stays in the L1 cache)

# exp(x) as 2^k p(x - k ln 2): k = round(x / ln 2) (adding 1.5 * 2^52 rounds to an integer,
# which then sits in the low bits of the sum), ln 2 in two parts (fdlibm's: k ln2_hi is exact),
# p the Taylor polynomial of degree 13 (|x - k ln 2| <= ln 2 / 2: truncation below 5e-18).
_LOG2E = 1.4426950408889634
_ROUND = 6755399441055744.0
_ROUND_BITS = int(np.array(_ROUND).view(np.int64))
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_EXP_COEFFS = tuple(1.0 / math.factorial(i) for i in range(13, -1, -1))  # Horner's order


@njit(cache=True, nogil=True, _nrt=False, error_model="numpy", level=None)
def _tanh_into(a, s, q):  # pragma: no cover - compiled
    """``a = tanh(a)`` in place over a contiguous row; ``s``, ``q`` scratch of ``a``'s size.

    ``tanh(a) = sign(a) (1 - r) / (1 + r)`` with ``r = exp(-2|a|)``, the exponential written
    out (above) so that LLVM vectorises the three loops, where a call of libm's ``exp`` per
    element cannot be; ``2^k`` is written into the exponent bits. ``-2|a|`` is clipped at -40,
    beyond which ``tanh`` is ±1 to the last bit. Within 3e-16 of NumPy's ``tanh``; NaN stays NaN.
    ``error_model="numpy"``: no Python zero-division check (``1 + r >= 1``), which would keep
    the division scalar.
    """
    n = a.size
    for i in range(n):
        s[i] = max(-2.0 * abs(a[i]), -40.0) * _LOG2E + _ROUND
    s_bits, q_bits = s.view(np.int64), q.view(np.int64)
    for i in range(n):
        q_bits[i] = (s_bits[i] - _ROUND_BITS + 1023) << 52  # 2^k
    for i in range(n):
        x = max(-2.0 * abs(a[i]), -40.0)
        k = s[i] - _ROUND
        r = (x - k * _LN2_HI) - k * _LN2_LO
        p = 0.0
        for c in _EXP_COEFFS:
            p = p * r + c
        e = p * q[i]
        a[i] = math.copysign((1.0 - e) / (1.0 + e), a[i])


@njit(cache=True, nogil=True, _nrt=False, error_model="numpy", level=None)
def _forward_rows(data, net, scale, out, work):  # pragma: no cover - compiled
    """``h = tanh(W1 x~ + b1)``, ``e = t - (g (W2 h + b2 [+ W21 x~]) + c)``; returns ``sum e^2``.

    Feature-major rows (one array row per feature, one column per data row): ``data`` =
    (z, t) with ``z = [x~; 1]`` (n_in + 1, N) and the targets (n_out, N); ``net`` = (w1b, w2b,
    direct) with ``w1b = [W1 | b1]``, ``w2b = [W2 | b2 | W21]`` (:meth:`NetLayout.unpack`);
    ``scale`` = (g, c) the output map; ``out`` = (h, e) written, (H, N) and (n_out, N);
    ``work`` = (s, q, y) scratch of one tile of rows each. Every sum runs in the order of the
    plain formulas, over a tile of rows at once (vectorised); ``sum e^2`` row by row.
    """
    (zt, tt), (w1b, w2b, direct), (gain, offset), (ht, et), (s, q, y) = (
        data, net, scale, out, work)
    n_in, n_h, n_out, n = zt.shape[0] - 1, ht.shape[0], et.shape[0], zt.shape[1]
    sse = 0.0
    for r0 in range(0, n, y.size):
        r1 = min(r0 + y.size, n)
        m = r1 - r0
        for j in range(n_h):
            a = ht[j, r0:r1]
            a[:] = w1b[j, n_in]
            for i in range(n_in):
                wji, x = w1b[j, i], zt[i, r0:r1]
                for r in range(m):
                    a[r] += wji * x[r]
            _tanh_into(a, s[:m], q[:m])
        yt = y[:m]
        for k in range(n_out):
            yt[:] = w2b[k, n_h]
            for j in range(n_h):
                wkj, h = w2b[k, j], ht[j, r0:r1]
                for r in range(m):
                    yt[r] += wkj * h[r]
            if direct:
                for i in range(n_in):
                    wki, x = w2b[k, n_h + 1 + i], zt[i, r0:r1]
                    for r in range(m):
                        yt[r] += wki * x[r]
            ek, tk, g, c = et[k, r0:r1], tt[k, r0:r1], gain[k], offset[k]
            for r in range(m):
                ek[r] = tk[r] - (g * yt[r] + c)
        for r in range(r0, r1):
            for k in range(n_out):
                sse += et[k, r] * et[k, r]
    return sse


@njit(cache=True, nogil=True, _nrt=False, level=None)
def _gram_features(rows, start, gain, direct, u):  # pragma: no cover - compiled
    """The Gram sums' features of rows ``start ..`` (as many as ``u`` holds, or the rest).

    ``rows`` = (h, z, e) feature-major (:func:`_forward_rows`); ``u`` (features, chunk) is
    written: the Jacobian features ``[d (x) z, h, 1, x~ (direct)]`` with ``d = 1 - h^2`` and
    ``g e`` below them. Returns the number of rows written.
    """
    ht, zt, et = rows
    n_h, nz, n_out = ht.shape[0], zt.shape[0], et.shape[0]
    m = min(u.shape[1], ht.shape[1] - start)
    nv = n_h * nz
    for j in range(n_h):
        h, dj, hj = ht[j, start : start + m], u[j * nz + nz - 1, :m], u[nv + j, :m]
        for r in range(m):
            hj[r] = h[r]
            dj[r] = 1.0 - h[r] * h[r]  # d_j z_last, z_last = 1
        for c in range(nz - 1):
            vjc, zc = u[j * nz + c, :m], zt[c, start : start + m]
            for r in range(m):
                vjc[r] = dj[r] * zc[r]
    u[nv + n_h, :m] = 1.0
    row = nv + n_h + 1
    if direct:
        for c in range(nz - 1):
            uc, zc = u[row, :m], zt[c, start : start + m]
            for r in range(m):
                uc[r] = zc[r]
            row += 1
    for k in range(n_out):
        uk, ek, g = u[row + k, :m], et[k, start : start + m], gain[k]
        for r in range(m):
            uk[r] = g * ek[r]
    return m


@dataclass(frozen=True)
class _Block:
    """One contiguous block of rows, feature-major, and the scratch its thread reuses.

    The data (``z``, ``t``), the forward pass it writes (``h``, ``e``), one tile's scratch of
    the forward pass, one chunk's features ``[u; g e]`` (:func:`_gram_features`) and their
    Gram matrix, of the chunk and summed over the block.
    """

    zt: FloatArray  # (n_in + 1, rows) [x~; 1]
    tt: FloatArray  # (n_out, rows) targets [target units]
    ht: FloatArray  # (H, rows) hidden activations (written by the forward pass)
    et: FloatArray  # (n_out, rows) errors [target units] (written by the forward pass)
    work: tuple[FloatArray, FloatArray, FloatArray]  # (tile,) x 3
    u: FloatArray  # (n_u + n_out, chunk) the Jacobian features and g e
    gram_chunk: FloatArray  # (n_u + n_out, n_u + n_out)
    gram: FloatArray  # (n_u + n_out, n_u + n_out) sums over the block


def _make_block(layout: NetLayout, z: FloatArray, t: FloatArray, chunk_rows: int) -> _Block:
    """The block of rows ``z`` (rows, n_in + 1), ``t`` (rows, n_out), feature-major."""
    n_rows, n_h = z.shape[0], layout.n_hidden
    n_ext = layout.n_hidden_params + layout.n_out_cols + layout.n_out
    tile = min(_TILE_ROWS, n_rows)
    return _Block(
        zt=np.ascontiguousarray(z.T), tt=np.ascontiguousarray(t.T),
        ht=np.empty((n_h, n_rows)), et=np.empty((layout.n_out, n_rows)),
        work=(np.empty(tile), np.empty(tile), np.empty(tile)),
        u=np.empty((n_ext, min(chunk_rows, n_rows))),
        gram_chunk=np.empty((n_ext, n_ext)), gram=np.empty((n_ext, n_ext)),
    )


def _forward(w: FloatArray, layout: NetLayout, gain: FloatArray, offset: FloatArray,
             blk: _Block) -> float:
    """The forward pass at the packed weights ``w`` into the block; its ``sum(e^2)``."""
    w1b, w2b = layout.unpack(w)
    return float(_forward_rows((blk.zt, blk.tt), (w1b, w2b, layout.direct), (gain, offset),
                               (blk.ht, blk.et), blk.work))


def _accumulate(layout: NetLayout, gain: FloatArray, blk: _Block) -> None:
    """The block's sum of the Gram matrix of ``[u; g e]`` into ``blk.gram``, chunk by chunk.

    ``u u^T`` of one array with its own transpose: NumPy computes it as a symmetric rank-k
    update (BLAS ``syrk``, half a general product's work).
    """
    gram, rows = blk.gram, (blk.ht, blk.zt, blk.et)
    gram[:] = 0.0
    for start in range(0, blk.ht.shape[1], blk.u.shape[1]):
        m = _gram_features(rows, start, gain, layout.direct, blk.u)
        uc = blk.u[:, :m]
        gram += np.matmul(uc, uc.T, out=blk.gram_chunk)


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
        z = np.hstack([self.xs, np.ones((n, 1))])
        n_blocks = max(1, min(n_jobs, -(-n // chunk_rows)))
        edges = np.linspace(0, n, n_blocks + 1).astype(int)
        self._blocks = [_make_block(layout, z[a:b], self.t[a:b], chunk_rows)
                        for a, b in zip(edges[:-1], edges[1:], strict=True)]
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
