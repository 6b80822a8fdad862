"""Normal equations of the output error method in shared/local block form.

The parameter vector is ``[shared (n_s), local of segment 0 (n_0), local of segment 1, ...]``;
a segment's local parameters (its initial conditions) touch only its own samples, so the
information matrix ``M = sum_k S_k^T R^-1 S_k`` is an arrow matrix::

    [ Mss  Ms0  Ms1 ... ]
    [ M0s  M00   0      ]
    [ M1s   0   M11     ]

:class:`BlockNormal` assembles it segment by segment (one contiguous matrix product per
segment), solves by the Schur complement ``Mss - sum_l Msl Mll^-1 Mls``, forms the inverse
(Cramer-Rao covariance) from the blocks, and checks identifiability block by block -- no
dense factorization of the whole matrix anywhere.
"""

from __future__ import annotations

import numpy as np

from flowangles.model.jacobian import BlockJacobian  # the model's type, re-exported here

__all__ = ["BlockJacobian", "BlockNormal", "jacobian_product", "segment_jacobian"]

_SINGULAR = 1e-12


def segment_jacobian(jac, seg: int | None = None) -> np.ndarray:
    """Rows of segment `seg` with its columns ``[shared, own local]``, (n, m, q).

    For a dense Jacobian (N, m, p), `seg` is ignored and the array returned as is.
    """
    if not isinstance(jac, BlockJacobian):
        return jac
    a, b = jac.segments[seg]
    if jac.full is not None:
        return jac.full[a:b, :, : jac.shared.shape[2] + jac.local[seg].shape[2]]
    return np.concatenate([jac.shared[a:b], jac.local[seg]], axis=2)


def jacobian_product(jac, d: np.ndarray) -> np.ndarray:
    """``S d``: (N, m) for a parameter vector `d` (p,), (N, m, k) for a matrix (p, k); `jac` a
    BlockJacobian or dense (N, m, p). Segment by segment, one BLAS product on the
    contiguous rows of ``full`` where there is one."""
    d = np.asarray(d, dtype=float)
    vec = d.ndim == 1
    d2 = d[:, None] if vec else d
    if not isinstance(jac, BlockJacobian):
        n, m, p = jac.shape
        out = (jac.reshape(-1, p) @ d2).reshape(n, m, -1)
        return out[:, :, 0] if vec else out
    ns = jac.shared.shape[2]
    n, m = jac.shared.shape[:2]
    out = np.empty((n, m, d2.shape[1]))
    o = ns
    for seg, (a, b) in enumerate(jac.segments):
        nl = jac.local[seg].shape[2]
        if jac.full is not None:
            s = jac.full[a:b]
            e = np.zeros((s.shape[2], d2.shape[1]))
            e[:ns], e[ns:ns + nl] = d2[:ns], d2[o:o + nl]
        else:
            s = segment_jacobian(jac, seg)
            e = np.concatenate([d2[:ns], d2[o:o + nl]])
        out[a:b] = (s.reshape(-1, s.shape[2]) @ e).reshape(b - a, m, -1)
        o += nl
    return out[:, :, 0] if vec else out


class BlockNormal:
    """Information matrix ``S^T W S`` and gradient ``S^T W r`` in arrow-block form.

    Parameters
    ----------
    jac : BlockJacobian or ndarray (N, m, p)
        Sensitivities (a dense one is a single block without local parameters).
    w : ndarray (N, m)
        Weights ``1/R_jj`` on valid samples, 0 elsewhere.
    r : ndarray (N, m)
        Residuals ``z - y`` (0 where not valid).
    """

    def __init__(self, jac, w: np.ndarray, r: np.ndarray) -> None:
        if isinstance(jac, BlockJacobian):
            ns = jac.shared.shape[2]
            segments = jac.segments
        else:
            ns = jac.shape[2]
            segments = ((0, jac.shape[0]),)
        self.ns = ns
        self.mss = np.zeros((ns, ns))
        self.gs = np.zeros(ns)
        self.msl, self.mll, self.gl = [], [], []
        for seg, (a, b) in enumerate(segments):
            s = segment_jacobian(jac, seg)
            q = s.shape[2]
            s2 = s.reshape(-1, q)
            ws = w[a:b].reshape(-1)
            sq = s2 * np.sqrt(ws)[:, None]
            m = sq.T @ sq  # symmetric rank-k update (BLAS syrk): half the products
            g = s2.T @ (ws * r[a:b].reshape(-1))
            self.mss += m[:ns, :ns]
            self.gs += g[:ns]
            if isinstance(jac, BlockJacobian):
                self.msl.append(m[:ns, ns:])
                self.mll.append(m[ns:, ns:])
                self.gl.append(g[ns:])
        self.offsets = np.cumsum([ns] + [m.shape[0] for m in self.mll])
        self.p = int(self.offsets[-1])

    # ------------------------------------------------------------------ pieces
    def gradient(self) -> np.ndarray:
        """``S^T W r`` (= -dJ/dtheta), shape (p,)."""
        return np.concatenate([self.gs, *self.gl]) if self.gl else self.gs.copy()

    def _local(self, free: np.ndarray, seg: int) -> np.ndarray:
        return free[self.offsets[seg] : self.offsets[seg + 1]]

    def dense(self) -> np.ndarray:
        """The full information matrix (p, p) (for tests and small problems)."""
        m = np.zeros((self.p, self.p))
        ns = self.ns
        m[:ns, :ns] = self.mss
        for seg, (msl, mll) in enumerate(zip(self.msl, self.mll, strict=True)):
            a, b = self.offsets[seg], self.offsets[seg + 1]
            m[:ns, a:b] = msl
            m[a:b, :ns] = msl.T
            m[a:b, a:b] = mll
        return m

    def _schur(self, free: np.ndarray):
        """Schur complement on the free shared parameters and the factors of each segment
        (kept for the last `free`: a Gauss-Newton iteration's check, step and bounds use the
        same; the caller must not modify them)."""
        key = np.asarray(free, dtype=bool).tobytes()
        if self.__dict__.get("_schur_key") != key:
            self._schur_key, self._schur_parts = key, self._schur_new(free)
        return self._schur_parts

    def _schur_new(self, free: np.ndarray):
        fs = np.array(free[: self.ns], dtype=bool)  # a copy: kept with the factors
        s = self.mss[np.ix_(fs, fs)].copy()
        parts = []
        for seg in range(len(self.mll)):
            fl = self._local(free, seg)
            if not fl.any():
                parts.append(None)
                continue
            mll = self.mll[seg][np.ix_(fl, fl)]
            msl = self.msl[seg][np.ix_(fs, fl)]
            inv_ll = np.linalg.inv(mll)
            b = inv_ll @ msl.T  # (nl, ns): Mll^-1 Mls
            s -= msl @ b
            parts.append((inv_ll, b))
        return fs, s, parts

    # ------------------------------------------------------------------ solves
    def solve(self, free: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve ``M x = rhs`` on the free parameters (x = 0 elsewhere)."""
        fs, s, parts = self._schur(free)
        x = np.zeros(self.p)
        bs = rhs[: self.ns][fs].copy()
        for seg, part in enumerate(parts):
            if part is not None:
                fl = self._local(free, seg)
                bs -= part[1].T @ rhs[self.offsets[seg] : self.offsets[seg + 1]][fl]
        xs = np.linalg.solve(s, bs) if fs.any() else np.zeros(0)
        x[: self.ns][fs] = xs
        for seg, part in enumerate(parts):
            if part is not None:
                inv_ll, b = part
                fl = self._local(free, seg)
                o = self.offsets[seg]
                rl = rhs[o : self.offsets[seg + 1]][fl]
                x[o : self.offsets[seg + 1]][fl] = inv_ll @ rl - b @ xs
        return x

    def inverse(self, free: np.ndarray) -> np.ndarray:
        """``M^-1`` on the free parameters, zero elsewhere (p, p), from the blocks."""
        fs, s, parts = self._schur(free)
        cov = np.zeros((self.p, self.p))
        s_inv = np.linalg.inv(s) if fs.any() else np.zeros((0, 0))
        idx_s = np.flatnonzero(fs)
        cov[np.ix_(idx_s, idx_s)] = s_inv
        rows, bs, inv_blocks = [], [], []
        for seg, part in enumerate(parts):
            if part is None:
                continue
            inv_ll, b = part
            idx = self.offsets[seg] + np.flatnonzero(self._local(free, seg))
            rows.append(idx)
            bs.append(b)
            inv_blocks.append((idx, inv_ll))
        if rows:
            idx_l = np.concatenate(rows)
            b_all = np.concatenate(bs, axis=0)  # (nL, ns)
            cross = -b_all @ s_inv  # local-shared block
            cov[np.ix_(idx_l, idx_s)] = cross
            cov[np.ix_(idx_s, idx_l)] = cross.T
            cov[np.ix_(idx_l, idx_l)] = b_all @ s_inv @ b_all.T
            for idx, inv_ll in inv_blocks:
                cov[np.ix_(idx, idx)] += inv_ll
        return cov

    def inverse_diagonal(self, free: np.ndarray) -> np.ndarray:
        """``diag(M^-1)`` on the free parameters (0 elsewhere), without the dense inverse."""
        fs, s, parts = self._schur(free)
        d = np.zeros(self.p)
        s_inv = np.linalg.inv(s) if fs.any() else np.zeros((0, 0))
        d[: self.ns][fs] = np.diag(s_inv)
        for seg, part in enumerate(parts):
            if part is None:
                continue
            inv_ll, b = part
            idx = self.offsets[seg] + np.flatnonzero(self._local(free, seg))
            d[idx] = np.diag(inv_ll) + np.einsum("ij,jk,ik->i", b, s_inv, b)
        return d

    # ------------------------------------------------------------------ identifiability
    def identifiability(self, free: np.ndarray, names) -> str:
        """Empty if ``M`` is regular on the free parameters, else a message naming them.

        Checked per block: each segment's local matrix, then the Schur complement of the
        shared parameters, both scaled to unit diagonal (a relative eigenvalue below 1e-12
        is singular).
        """
        diag = np.concatenate([np.diag(self.mss), *(np.diag(m) for m in self.mll)])
        idx = np.flatnonzero(free)
        dead = idx[~(diag[idx] > 0)]
        if dead.size:
            return ("not identifiable: parameter(s) " + ", ".join(names[i] for i in dead)
                    + " have no influence on the outputs")
        for seg in range(len(self.mll)):
            fl = self._local(free, seg)
            if fl.any():
                msg = _singular(self.mll[seg][np.ix_(fl, fl)],
                                self.offsets[seg] + np.flatnonzero(fl), names)
                if msg:
                    return msg
        fs = free[: self.ns]
        if fs.any():
            _, s, _ = self._schur(free)
            # a shared parameter whose information is all explained by local ones
            return _singular(s, np.flatnonzero(fs), names, ref=np.diag(self.mss)[fs])
        return ""


def _singular(m: np.ndarray, idx: np.ndarray, names, ref: np.ndarray | None = None) -> str:
    """Message if the symmetric `m` (rows = parameters `idx`) is singular, else ''."""
    d = np.diag(m) if ref is None else ref
    dead = ~(np.diag(m) > _SINGULAR * d)
    parts = []
    if dead.any():
        parts.append(", ".join(names[i] for i in idx[dead])
                     + " not determined by the data beyond the other parameters")
    keep = np.flatnonzero(~dead)
    if keep.size:
        sc = 1.0 / np.sqrt(d[keep])
        evals, evecs = np.linalg.eigh(m[np.ix_(keep, keep)] * sc[:, None] * sc[None, :])
        if evals[0] < _SINGULAR * max(evals[-1], 1.0):
            vec = np.abs(evecs[:, 0])
            worst = idx[keep][np.argsort(vec)[::-1][: max(2, int((vec > 0.3).sum()))]]
            parts.append("the combination of " + ", ".join(names[i] for i in worst)
                         + " is not determined by the data")
    return ("not identifiable: information matrix singular; " + "; ".join(parts)) if parts else ""
