"""Compiled (numba) loops of the descriptor's point passes, bit-identical to the numpy steps.

The numpy code of :mod:`skslice._normalize`, :mod:`skslice._slicing` and
:mod:`skslice._persistence` is the reference: each kernel here performs the
same floating-point operations in the same order on each value (per-cloud sums
are exact, so their order does not matter), and the tests compare both paths
bit for bit. numpy needs one pass over all points per operation (about a
hundred passes and two hundred calls per group of clouds for the normaliser,
a sort for the slicer); a kernel makes two to four passes over each cloud with
its values in registers, which is what brings the descriptor to a fraction of
a millisecond per cloud.

The projection on the box axes is the one place where numpy hands the
arithmetic to BLAS (a 3x3 by 3xn product). Its rounding is that of the BLAS
kernel: :func:`projection_mode` finds, once, which of the two formulas below
the BLAS of this process computes (a fused multiply-add chain, as OpenBLAS's
Haswell kernels, or plain products and sums), and the compiled path is used
only when one of them matches.

The persistence images are sums of outer products of pixel masses, added
point after point (:func:`image_sums`); the numpy reference adds the same
products in the same order.

Without numba (or with ``SKSLICE_COMPILED=0`` in the environment) every step
runs its numpy code.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np

__all__ = ["enabled", "projection_mode"]

try:  # pragma: no cover - exercised by the environment, not by a test
    import numba
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic
except ImportError:  # pragma: no cover
    numba = None

#: Projection formulas: ``fma(a2, p2, fma(a1, p1, a0 * p0))``, or ``(a0 p0 + a1 p1) + a2 p2``.
FMA_CHAIN, PLAIN = 0, 1


def enabled() -> bool:
    """Return whether the compiled kernels are in use (numba importable, not switched off)."""
    return numba is not None and os.environ.get("SKSLICE_COMPILED", "1") != "0"


if numba is not None:

    @intrinsic
    def _fma(typingctx, a, b, c):
        """Return ``a * b + c`` with one rounding (LLVM's fma intrinsic)."""
        sig = types.float64(types.float64, types.float64, types.float64)

        def codegen(context, builder, signature, args):
            d = ir.DoubleType()
            fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
            return builder.call(fn, args)

        return sig, codegen

    _jit = functools.partial(numba.njit, cache=True, nogil=True, error_model="numpy")

    @_jit
    def _dot3(a0, a1, a2, p0, p1, p2, mode):
        if mode == FMA_CHAIN:
            return _fma(a2, p2, _fma(a1, p1, a0 * p0))
        return (a0 * p0 + a1 * p1) + a2 * p2

    @_jit
    def _project_columns(A, P, mode):
        """Return ``A @ P`` for a 3x3 ``A`` and a 3xn ``P``, by formula ``mode``."""
        out = np.empty_like(P)
        for j in range(P.shape[1]):
            for r in range(3):
                out[r, j] = _dot3(A[r, 0], A[r, 1], A[r, 2], P[0, j], P[1, j], P[2, j], mode)
        return out

    @_jit
    def minmax(P, starts, sizes):
        """Return the per-cloud minima and maxima (3, m) of the rows of ``P`` (N, 3)."""
        m = starts.size
        lo = np.empty((3, m))
        hi = np.empty((3, m))
        for c in range(m):
            a = starts[c]
            l0, l1, l2 = P[a, 0], P[a, 1], P[a, 2]
            h0, h1, h2 = l0, l1, l2
            for i in range(a + 1, a + sizes[c]):
                x, y, z = P[i, 0], P[i, 1], P[i, 2]
                l0, h0 = min(l0, x), max(h0, x)
                l1, h1 = min(l1, y), max(h1, y)
                l2, h2 = min(l2, z), max(h2, z)
            lo[0, c], lo[1, c], lo[2, c] = l0, l1, l2
            hi[0, c], hi[1, c], hi[2, c] = h0, h1, h2
        return lo, hi

    # The sums below add integers (values rounded to a grid) whose partial sums
    # stay below 2**53: exact in int64 as in float64, and faster.

    @_jit
    def grid_sums(P, starts, sizes, grid):
        """Return the per-cloud sums (m, 3) of ``rint(P * 2**grid)``: exact."""
        m = starts.size
        out = np.zeros((m, 3))
        for c in range(m):
            s = math.ldexp(1.0, grid[c])
            t0 = t1 = t2 = 0
            for i in range(starts[c], starts[c] + sizes[c]):
                t0 += np.int64(np.rint(P[i, 0] * s))
                t1 += np.int64(np.rint(P[i, 1] * s))
                t2 += np.int64(np.rint(P[i, 2] * s))
            out[c, 0], out[c, 1], out[c, 2] = t0, t1, t2
        return out

    @_jit
    def centre_products(P, starts, sizes, mean, half):
        """Return the sums (m, 6) of ``rint(w_i w_j)``, ``w = (P - mean) 2**half``.

        Columns in the order (0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2).
        """
        m = starts.size
        out = np.zeros((m, 6))
        for c in range(m):
            s = math.ldexp(1.0, half[c])
            mx, my, mz = mean[c, 0], mean[c, 1], mean[c, 2]
            t0 = t1 = t2 = t3 = t4 = t5 = 0
            for i in range(starts[c], starts[c] + sizes[c]):
                x = P[i, 0] - mx
                y = P[i, 1] - my
                z = P[i, 2] - mz
                x *= s
                y *= s
                z *= s
                t0 += np.int64(np.rint(x * x))
                t1 += np.int64(np.rint(x * y))
                t2 += np.int64(np.rint(x * z))
                t3 += np.int64(np.rint(y * y))
                t4 += np.int64(np.rint(y * z))
                t5 += np.int64(np.rint(z * z))
            out[c, 0], out[c, 1], out[c, 2] = t0, t1, t2
            out[c, 3], out[c, 4], out[c, 5] = t3, t4, t5
        return out

    @_jit
    def _project_cloud(P, a, b, m, A, mode, out):
        """Write ``A @ (P[i] - m)`` to ``out[i]`` for rows ``a`` to ``b``, by formula ``mode``."""
        a00, a01, a02 = A[0, 0], A[0, 1], A[0, 2]
        a10, a11, a12 = A[1, 0], A[1, 1], A[1, 2]
        a20, a21, a22 = A[2, 0], A[2, 1], A[2, 2]
        m0, m1, m2 = m[0], m[1], m[2]
        if mode == FMA_CHAIN:
            for i in range(a, b):
                p0, p1, p2 = P[i, 0] - m0, P[i, 1] - m1, P[i, 2] - m2
                out[i, 0] = _fma(a02, p2, _fma(a01, p1, a00 * p0))
                out[i, 1] = _fma(a12, p2, _fma(a11, p1, a10 * p0))
                out[i, 2] = _fma(a22, p2, _fma(a21, p1, a20 * p0))
        else:
            for i in range(a, b):
                p0, p1, p2 = P[i, 0] - m0, P[i, 1] - m1, P[i, 2] - m2
                out[i, 0] = (a00 * p0 + a01 * p1) + a02 * p2
                out[i, 1] = (a10 * p0 + a11 * p1) + a12 * p2
                out[i, 2] = (a20 * p0 + a21 * p1) + a22 * p2

    @_jit
    def project_cubes(P, starts, sizes, mean, axes, grid, mode, out):
        """Project cloud ``c`` (centred) on ``axes[c]`` into ``out``; return sums of x**3 rounded.

        The sums are of ``rint(x**3 2**grid)``.
        """
        m = starts.size
        sums = np.zeros(m)
        for c in range(m):
            a, b = starts[c], starts[c] + sizes[c]
            _project_cloud(P, a, b, mean[c], axes[c], mode, out)
            s = math.ldexp(1.0, grid[c])
            t = 0
            for i in range(a, b):
                x = out[i, 0]
                t += np.int64(np.rint(x * x * x * s))
            sums[c] = t
        return sums

    @_jit
    def end_counts(proj, starts, sizes, boundary, occ, sign, occlusion_end):
        """Count, per occluded cloud, the boundary points within ``occlusion_end`` of each x end.

        ``x = sign * proj[:, 0]``; ``boundary`` is the concatenated boundary mask.
        """
        m = starts.size
        at_start = np.zeros(m, dtype=np.int64)
        at_end = np.zeros(m, dtype=np.int64)
        for c in range(m):
            if not occ[c]:
                continue
            a, b = starts[c], starts[c] + sizes[c]
            lo = hi = sign[c] * proj[a, 0]
            for i in range(a + 1, b):
                x = sign[c] * proj[i, 0]
                lo = min(lo, x)
                hi = max(hi, x)
            band = occlusion_end * (hi - lo)
            first, last = lo + band, hi - band
            for i in range(a, b):
                if boundary[i]:
                    x = sign[c] * proj[i, 0]
                    if x <= first:
                        at_start[c] += 1
                    if x >= last:
                        at_end[c] += 1
        return at_start, at_end

    @_jit
    def finish(proj, starts, sizes, sx, sy, mx, my, rot, q):
        """Apply the signs, mirror, turn about y and shift to the first octant; return extremes.

        ``proj`` (N, 3) box coordinates; x and y are multiplied by ``sx``,
        ``sy`` (the sign rules), their per-cloud extremes (3, m) are returned,
        then by ``mx``, ``my`` (the mirror); ``q`` receives ``R proj - shift``
        clamped at 0, and the per-cloud shift (3, m) is returned too.
        """
        m = starts.size
        lo = np.empty((3, m))
        hi = np.empty((3, m))
        shift = np.empty((3, m))
        r00, r02, r20, r22 = rot[0, 0], rot[0, 2], rot[2, 0], rot[2, 2]
        for c in range(m):
            a, b = starts[c], starts[c] + sizes[c]
            l0 = l1 = l2 = np.inf
            h0 = h1 = h2 = -np.inf
            s0 = s1 = s2 = np.inf
            fx, fy, gx, gy = sx[c], sy[c], mx[c], my[c]
            for i in range(a, b):
                x = proj[i, 0] * fx
                y = proj[i, 1] * fy
                z = proj[i, 2]
                l0, h0 = min(l0, x), max(h0, x)
                l1, h1 = min(l1, y), max(h1, y)
                l2, h2 = min(l2, z), max(h2, z)
                x *= gx
                y *= gy
                q0 = x * r00 + z * r02
                q2 = x * r20 + z * r22
                q[i, 0], q[i, 1], q[i, 2] = q0, y, q2
                s0, s1, s2 = min(s0, q0), min(s1, y), min(s2, q2)
            for i in range(a, b):
                v0, v1, v2 = q[i, 0] - s0, q[i, 1] - s1, q[i, 2] - s2
                q[i, 0] = v0 if v0 > 0.0 else 0.0
                q[i, 1] = v1 if v1 > 0.0 else 0.0
                q[i, 2] = v2 if v2 > 0.0 else 0.0
            lo[0, c], lo[1, c], lo[2, c] = l0, l1, l2
            hi[0, c], hi[1, c], hi[2, c] = h0, h1, h2
            shift[0, c], shift[1, c], shift[2, c] = s0, s1, s2
        return lo, hi, shift

    @_jit
    def moments(P, starts, sizes, bits):
        """Per-cloud extremes, means and centred second moments, cloud after cloud.

        ``minmax``, ``grid_sums`` and ``centre_products`` on each cloud in
        turn (its points stay in the cache), with the exponents between them
        as ``_normalize._frames_compiled`` computes them: returns the minima
        and maxima (3, m), the means (m, 3), the exponents ``radius_exp`` and
        ``half`` (m,) and the sums of products (m, 6).
        """
        m = starts.size
        lo = np.empty((3, m))
        hi = np.empty((3, m))
        mean = np.empty((m, 3))
        radius_exp = np.empty(m, dtype=np.int64)
        half = np.empty(m, dtype=np.int64)
        sums = np.empty((m, 6))
        at = np.zeros(1, dtype=np.int64)
        g = np.empty(1, dtype=np.int64)
        for c in range(m):
            pc = P[starts[c] : starts[c] + sizes[c]]
            n = sizes[c : c + 1]
            lc, hc = minmax(pc, at, n)
            big = 0.0
            for k in range(3):
                lo[k, c], hi[k, c] = lc[k, 0], hc[k, 0]
                big = max(big, max(hc[k, 0], -lc[k, 0]))
            g[0] = bits[c] - math.frexp(big)[1]
            total = grid_sums(pc, at, n, g)
            radius = 0.0
            for k in range(3):
                mean[c, k] = math.ldexp(total[0, k], -g[0]) / sizes[c]
                radius = max(radius, max(hi[k, c] - mean[c, k], mean[c, k] - lo[k, c]))
            radius_exp[c] = math.frexp(radius * (1.0 + 2.0**-40))[1]
            half[c] = (bits[c] - 2 * radius_exp[c]) // 2
            sums[c] = centre_products(pc, at, n, mean[c : c + 1], half[c : c + 1])[0]
        return lo, hi, mean, radius_exp, half, sums

    @_jit
    def box_points(P, starts, sizes, mean, axes, grid3, mode, occ, boundary, end, mx, my, rot):
        """Project, fix the x and y signs and finish each cloud in turn, as ``_normalize``.

        ``project_cubes``, ``end_counts`` (occluded clouds) and ``finish`` on
        each cloud with its box coordinates in one buffer of the largest
        cloud's size; the finished points overwrite ``P``. Returns the
        extremes (3, m), the shift (3, m), and per cloud the sign of x and
        whether x and y were turned (the ``flip`` of ``_frames_compiled``).
        """
        m = starts.size
        lo = np.empty((3, m))
        hi = np.empty((3, m))
        shift = np.empty((3, m))
        sign_x = np.empty(m)
        flip = np.zeros(m, dtype=np.bool_)
        buf = np.empty((sizes.max() if m else 0, 3))
        at = np.zeros(1, dtype=np.int64)
        sx = np.empty(1)
        sy = np.empty(1)
        for c in range(m):
            a, b = starts[c], starts[c] + sizes[c]
            n = sizes[c : c + 1]
            proj = buf[: b - a]
            cubes = project_cubes(
                P[a:b], at, n, mean[c : c + 1], axes[c : c + 1], grid3[c : c + 1], mode, proj
            )
            flip_x = math.ldexp(cubes[0], -grid3[c]) < 0
            sx[0] = -1.0 if flip_x else 1.0
            towards_end = False
            if occ[c]:
                s, e = end_counts(proj, at, n, boundary[a:b], occ[c : c + 1], sx, end)
                towards_end = s[0] > e[0]
            flip[c] = flip_x ^ towards_end
            if towards_end:
                sx[0] *= -1.0
            sy[0] = -1.0 if flip[c] else 1.0
            lc, hc, sc = finish(proj, at, n, sx, sy, mx[c : c + 1], my[c : c + 1], rot, P[a:b])
            for k in range(3):
                lo[k, c], hi[k, c], shift[k, c] = lc[k, 0], hc[k, 0], sc[k, 0]
            sign_x[c] = sx[0]
        return lo, hi, shift, sign_x, flip

    @_jit
    def slice_sort(P, starts, sizes, thickness, max_slices, xy, key):
        """Cut each cloud into slices by a stable counting sort, as ``_slicing._slice_group``.

        Writes the (x, y) points (N, 2) in (cloud, slice) order measured from
        each cloud's minimum corner to ``xy``, using ``key`` (N,) for each
        point's slice (both allocated by the caller: numpy asks the kernel for
        huge pages for large arrays); returns ``xy``, the points of every slice
        and the slices of every cloud; a cloud with more than ``max_slices``
        slices stops the work and is returned as ``-1 - index`` in place of
        the slice counts. One cloud after the other: its extremes, keys and
        sorted points while its points are in the cache.
        """
        m = starts.size
        n_slices = np.empty(m, dtype=np.int64)
        counts = np.zeros(max(64, 8 * m), dtype=np.int64)  # grown when more slices come
        pos = np.empty(max_slices, dtype=np.int64)
        at0 = np.zeros(1, dtype=np.int64)
        first = 0
        for c in range(m):
            a, b = starts[c], starts[c] + sizes[c]
            lo, hi = minmax(P[a:b], at0, sizes[c : c + 1])
            ns = np.int64(np.floor((hi[2, 0] - lo[2, 0]) / thickness)) + 1
            if ns > max_slices:
                return xy[:0], np.empty(0, dtype=np.int64), np.array([-1 - c])
            n_slices[c] = ns
            if first + ns > counts.size:
                grown = np.zeros(max(2 * counts.size, first + ns), dtype=np.int64)
                grown[:first] = counts[:first]
                counts = grown
            z0 = lo[2, 0]
            for i in range(a, b):
                k = np.int64(np.floor((P[i, 2] - z0) / thickness))
                key[i] = k
                counts[first + k] += 1
            # exclusive prefix sums: where each slice's points start
            at = a
            for k in range(ns):
                pos[k] = at
                at += counts[first + k]
            x0, y0 = lo[0, 0], lo[1, 0]
            for i in range(a, b):
                k = key[i]
                j = pos[k]
                xy[j, 0] = P[i, 0] - x0
                xy[j, 1] = P[i, 1] - y0
                pos[k] = j + 1
            first += ns
        return xy, counts[:first].copy(), n_slices

    @_jit
    def column_extents(xy, slice_sizes, column_width, max_columns):
        """Find, per slice, each column's ``(birth, death)`` with positive persistence, by column.

        Returns the points (d, 2) of all slices, the points of each slice and
        a status: 0, or 1 for a negative x, 2 for a slice of more than
        ``max_columns`` columns (the work stops; the caller takes another path).
        """
        n_slices = slice_sizes.size
        per_slice = np.zeros(n_slices, dtype=np.int64)
        out = np.empty((xy.shape[0], 2))
        n_out = 0
        a = 0
        lo_buf = np.empty(64)
        hi_buf = np.empty(64)
        for s in range(n_slices):
            b = a + slice_sizes[s]
            top = 0.0
            for i in range(a, b):
                if not xy[i, 0] >= 0.0:
                    return out[:0], per_slice, 1
                top = max(top, xy[i, 0])
            n_cols = np.int64(np.floor(top / column_width)) + 1
            if n_cols > max_columns:
                return out[:0], per_slice, 2
            if n_cols > lo_buf.size:
                lo_buf = np.empty(2 * n_cols)
                hi_buf = np.empty(2 * n_cols)
            lo_buf[:n_cols] = np.inf
            hi_buf[:n_cols] = -np.inf
            for i in range(a, b):
                j = np.int64(np.floor(xy[i, 0] / column_width))
                y = xy[i, 1]
                if y < lo_buf[j]:
                    lo_buf[j] = y
                if y > hi_buf[j]:
                    hi_buf[j] = y
            for j in range(n_cols if b > a else 0):
                pers = hi_buf[j] - lo_buf[j]
                if pers > 0:
                    birth = (j + 1) * column_width
                    out[n_out, 0] = birth
                    out[n_out, 1] = birth + pers
                    n_out += 1
                    per_slice[s] += 1
            a = b
        return out[:n_out].copy(), per_slice, 0  # not the whole buffer's memory

    @_jit
    def image_sums(mb, mp, first, sizes, dest, out):
        """Write the image of diagram ``i`` to row ``dest[i]`` of ``out``, as ``_images``.

        The image is ``sum_k outer(mb[f + k], mp[f + k])`` over the diagram's
        points ``k = 0 .. sizes[i] - 1`` (``f = first[i]``), flattened
        birth-major: the first point's products, then each further point's
        products added in point order, every product and sum rounded on its
        own, so that a pixel is the same whatever the other diagrams are.
        """
        nb, npers = mb.shape[1], mp.shape[1]
        for i in range(sizes.size):
            row = out[dest[i]]
            f = first[i]
            for p in range(nb):
                a = mb[f, p]
                for q in range(npers):
                    row[p * npers + q] = a * mp[f, q]
            for k in range(f + 1, f + sizes[i]):
                for p in range(nb):
                    a = mb[k, p]
                    for q in range(npers):
                        row[p * npers + q] += a * mp[k, q]


@functools.cache
def projection_mode() -> int | None:
    """Return the formula of numpy's 3x3 by 3xn product here (``FMA_CHAIN`` or ``PLAIN``).

    None without numba or when neither formula reproduces numpy's
    product bit for bit on random data (the numpy path is then used).
    """
    if numba is None:
        return None
    rng = np.random.default_rng(0)
    A, P = rng.normal(size=(3, 3)), rng.normal(size=(3, 4099))
    want = A @ P
    for mode in (FMA_CHAIN, PLAIN):
        if np.array_equal(_project_columns(A, P, mode), want):
            return mode
    return None
