"""Numba kernels for :mod:`foamgeo.voxels` and :mod:`foamgeo.points` (arrays only).

The voxeliser works on a *sample grid*: voxel ``(k, j, i)`` of spacing ``h`` is sampled at
``s**3`` points ``origin + (index * s + m + 0.5) * h / s`` (``m`` in ``0..s-1`` per axis);
``s = 1`` samples the voxel centre only. Sample planes of constant z are rasterised one
at a time, primitive by primitive: for each sample row (constant y) the x-interval a
primitive can cover is solved analytically (exactly for a sphere; for a strut, the
interval of its bounding capped cylinder), and for a strut every sample in that interval
is then tested exactly against the two-cone profile.

Parallelism: the primitives are binned by voxel layer (each primitive into every layer
its z-extent touches), and the layers are processed with ``prange``; an iteration writes
only its own layer ``mask[k]`` (and ``gray[k]``), so no two threads write the same
memory. Kernels assume valid input (checked in :mod:`foamgeo.voxels`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["bin_layers", "voxelise"]


@njit(cache=True)
def _sample_range(lo, hi, origin, step, n):
    """Indices ``[first, last]`` of samples ``origin + (m + 0.5) step`` in ``[lo, hi]``, clipped."""
    a = (lo - origin) / step - 0.5
    b = (hi - origin) / step - 0.5
    # Clip in float first, so far-away primitives cannot overflow the integer cast.
    a = min(max(a, -1.0), n + 1.0)
    b = min(max(b, -2.0), n + 1.0)
    first = max(np.int64(math.ceil(a)), 0)
    last = min(np.int64(math.floor(b)), n - 1)
    return first, last


@njit(cache=True)
def bin_layers(zlo, zhi, z0, hz, s, nz):
    """CSR lists of the primitives whose z-extent meets the samples of each voxel layer.

    Parameters
    ----------
    zlo, zhi : (p,) float64, m
        z-extent of each primitive.
    z0, hz : float, m
        Grid origin and voxel spacing along z.
    s : int
        Samples per voxel per axis.
    nz : int
        Number of voxel layers.

    Returns
    -------
    offsets : (nz + 1,) int64
    items : (offsets[-1],) int64
        Layer ``k`` holds primitives ``items[offsets[k]:offsets[k + 1]]``.
    """
    p = len(zlo)
    klo = np.empty(p, np.int64)
    khi = np.empty(p, np.int64)
    counts = np.zeros(nz + 1, np.int64)
    hs = hz / s
    for q in range(p):
        first, last = _sample_range(zlo[q], zhi[q], z0, hs, nz * s)
        if first > last:
            klo[q] = 0
            khi[q] = -1
            continue
        klo[q] = first // s
        khi[q] = last // s
        for k in range(klo[q], khi[q] + 1):
            counts[k + 1] += 1
    offsets = np.cumsum(counts)
    items = np.empty(offsets[-1], np.int64)
    fill = offsets[:-1].copy()
    for q in range(p):
        for k in range(klo[q], khi[q] + 1):
            items[fill[k]] = q
            fill[k] += 1
    return offsets, items


@njit(cache=True)
def _raster_plane(zc, buf, rlo, rhi, items, y0, hy, x0, hx,
                  a, u, length, end_r, mid_r, bound_r, s_ylo, s_yhi, centres, node_r):
    """Set ``buf[J, I]`` for every sample of plane ``z = zc`` inside a listed primitive.

    ``buf`` is ``(ny_samples, nx_samples)``; ``rlo``/``rhi`` record, per sample row, the
    range of columns that may have been set. Items below ``len(length)`` are struts,
    the rest node spheres.
    """
    nyf, nxf = buf.shape
    ns = len(length)
    for q in items:
        if q < ns:
            ax, ay, az = a[q, 0], a[q, 1], a[q, 2]
            ux, uy, uz = u[q, 0], u[q, 1], u[q, 2]
            ln, re, rm, rb = length[q], end_r[q], mid_r[q], bound_r[q]
            jfirst, jlast = _sample_range(s_ylo[q], s_yhi[q], y0, hy, nyf)
            wz = zc - az
            aa = 1.0 - ux * ux
            for jj in range(jfirst, jlast + 1):
                wy = y0 + (jj + 0.5) * hy - ay
                tq = uy * wy + uz * wz          # axial coordinate at X = x - ax = 0
                q2 = wy * wy + wz * wz
                # Axial range 0 <= ux X + tq <= ln.
                if abs(ux) > 1e-12:
                    xa = -tq / ux
                    xb = (ln - tq) / ux
                    xlo, xhi = min(xa, xb), max(xa, xb)
                else:
                    if tq < 0.0 or tq > ln:
                        continue
                    xlo, xhi = -np.inf, np.inf
                # Radial range of the bounding cylinder: aa X^2 + 2 bb X + cc <= 0.
                bb = -ux * tq
                cc = q2 - tq * tq - rb * rb
                if aa > 1e-12:
                    disc = bb * bb - aa * cc
                    if disc < 0.0:
                        continue
                    sq = math.sqrt(disc)
                    xlo = max(xlo, (-bb - sq) / aa)
                    xhi = min(xhi, (-bb + sq) / aa)
                elif cc > 1e-12 * rb * rb:
                    continue
                if xlo > xhi:
                    continue
                pad = 1e-9 * hx
                ifirst, ilast = _sample_range(xlo + ax - pad, xhi + ax + pad, x0, hx, nxf)
                if ifirst > ilast:
                    continue
                row = buf[jj]
                hit_lo, hit_hi = nxf, -1
                for ii in range(ifirst, ilast + 1):
                    if row[ii]:
                        continue
                    xx = x0 + (ii + 0.5) * hx - ax
                    t = ux * xx + tq
                    if t < 0.0 or t > ln:
                        continue
                    d2 = xx * xx + q2 - t * t
                    tau = t / ln
                    r = re + (rm - re) * 2.0 * min(tau, 1.0 - tau)
                    if d2 <= r * r:
                        row[ii] = True
                        hit_lo = min(hit_lo, ii)
                        hit_hi = ii
                if hit_hi >= 0:
                    rlo[jj] = min(rlo[jj], hit_lo)
                    rhi[jj] = max(rhi[jj], hit_hi)
        else:
            c = q - ns
            cx, cy, cz = centres[c, 0], centres[c, 1], centres[c, 2]
            r = node_r[c]
            wz = zc - cz
            rem_z = r * r - wz * wz
            if rem_z < 0.0:
                continue
            half_y = math.sqrt(rem_z)
            jfirst, jlast = _sample_range(cy - half_y, cy + half_y, y0, hy, nyf)
            for jj in range(jfirst, jlast + 1):
                wy = y0 + (jj + 0.5) * hy - cy
                rem = rem_z - wy * wy
                if rem < 0.0:
                    continue
                half_x = math.sqrt(rem)
                ifirst, ilast = _sample_range(cx - half_x, cx + half_x, x0, hx, nxf)
                if ifirst > ilast:
                    continue
                buf[jj, ifirst:ilast + 1] = True
                rlo[jj] = min(rlo[jj], ifirst)
                rhi[jj] = max(rhi[jj], ilast)


@njit(cache=True, parallel=True)
def voxelise(mask, gray, write_gray, s, origin, spacing, offsets, items,
             a, u, length, end_r, mid_r, bound_r, s_ylo, s_yhi, centres, node_r):
    """Fill ``mask`` (and ``gray``) from strut and sphere primitives, layer-parallel.

    Parameters
    ----------
    mask : (nz, ny, nx) bool
        Output, all False on entry.
    gray : (nz, ny, nx) float32
        Output sample fraction when ``write_gray`` (otherwise any array, untouched).
    write_gray : bool
    s : int
        Samples per voxel per axis; ``mask = fraction >= 0.5`` (``s = 1``: centre inside).
    origin, spacing : (3,) float64, m
        Grid corner and voxel spacing, (z, y, x).
    offsets, items : int64
        From :func:`bin_layers`.
    a, u : (k, 3) float64
        Strut start points (x, y, z), m, and unit axis vectors.
    length, end_r, mid_r, bound_r : (k,) float64, m
        Strut length, end and mid-span radius, and a radius bounding both.
    s_ylo, s_yhi : (k,) float64, m
        y-extent of each strut.
    centres : (p, 3) float64, m
        Node sphere centres (x, y, z).
    node_r : (p,) float64, m
    """
    nz, ny, nx = mask.shape
    z0, y0, x0 = origin[0], origin[1], origin[2]
    hz, hy, hx = spacing[0] / s, spacing[1] / s, spacing[2] / s
    total = s * s * s
    for k in prange(nz):
        layer_items = items[offsets[k]:offsets[k + 1]]
        if len(layer_items) == 0:
            continue
        nyf, nxf = ny * s, nx * s
        rlo = np.full(nyf, nxf, np.int64)
        rhi = np.full(nyf, -1, np.int64)
        if s == 1:
            zc = z0 + (k + 0.5) * hz
            _raster_plane(zc, mask[k], rlo, rhi, layer_items, y0, hy, x0, hx,
                          a, u, length, end_r, mid_r, bound_r, s_ylo, s_yhi, centres, node_r)
            if write_gray:
                for j in range(ny):
                    for i in range(rlo[j], rhi[j] + 1):
                        if mask[k, j, i]:
                            gray[k, j, i] = 1.0
            continue
        buf = np.zeros((nyf, nxf), np.bool_)
        counts = np.zeros((ny, nx), np.int32)
        touched_lo = np.full(ny, nx, np.int64)
        touched_hi = np.full(ny, -1, np.int64)
        for m in range(s):
            zc = z0 + (k * s + m + 0.5) * hz
            _raster_plane(zc, buf, rlo, rhi, layer_items, y0, hy, x0, hx,
                          a, u, length, end_r, mid_r, bound_r, s_ylo, s_yhi, centres, node_r)
            for jj in range(nyf):
                if rhi[jj] < rlo[jj]:
                    continue
                j = jj // s
                touched_lo[j] = min(touched_lo[j], rlo[jj] // s)
                touched_hi[j] = max(touched_hi[j], rhi[jj] // s)
                for ii in range(rlo[jj], rhi[jj] + 1):
                    if buf[jj, ii]:
                        counts[j, ii // s] += 1
                        buf[jj, ii] = False
                rlo[jj] = nxf
                rhi[jj] = -1
        for j in range(ny):
            for i in range(touched_lo[j], touched_hi[j] + 1):
                n_in = counts[j, i]
                if 2 * n_in >= total:
                    mask[k, j, i] = True
                if write_gray:
                    gray[k, j, i] = np.float32(n_in / total)
