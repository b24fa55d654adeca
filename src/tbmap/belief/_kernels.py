"""The fast Möbius transform's inner loops: numpy always, numba when installed.

The numpy path handles the lowest bits with one small matrix product (numpy's strided
loops are slow when their inner runs are a few elements long) and the other bits with
in-place strided sums. The numba path, used for vectors of at least ``NUMBA_MIN_SIZE``
entries when the optional ``numba`` package is importable and ``TBMAP_NUMBA`` is not
``0``, runs the low bits block by block inside the cache, then the high bits in full
passes. Both compute the same sums in exact arithmetic.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "NUMBA_MIN_SIZE",
    "numba_available",
    "numba_installed",
    "set_numba",
    "sparse_steps",
    "transform_rows",
]

NUMBA_MIN_SIZE = 1 << 12
"""Shorter vectors take the numpy path: the compiled kernel would not pay its call cost."""

_LOW_BITS = 4  # bits done by one (2**b x 2**b) matrix product on the numpy path
_MATMUL_ROWS = 2048  # rows of one product of the low bits, small enough for one thread
_BLOCK_BITS = 14  # the numba kernel's cache block: 2**14 float64 = 128 KiB


@functools.cache
def _zeta(bits: int, superset: bool, inverse: bool) -> NDArray[np.float64]:
    """Return Z with (row @ Z)[A] = the transform of a row of 2**bits entries."""
    index = np.arange(1 << bits)
    a, b = index[None, :], index[:, None]  # Z[B, A]
    z: NDArray[np.float64] = (((a & b) == a) if superset else ((a & b) == b)).astype(np.float64)
    if inverse:
        sizes = np.array([bin(i).count("1") for i in index])
        signs: NDArray[np.float64] = (-1.0) ** (sizes[:, None] + sizes[None, :])
        z = z * signs
    z.flags.writeable = False
    return z


def _numpy_rows(rows: NDArray[np.float64], n: int, superset: bool, inverse: bool) -> None:
    low = min(_LOW_BITS, n)
    blocks = rows.reshape(-1, 1 << low)
    zeta = _zeta(low, superset, inverse)
    # Small products: a large one makes BLAS start threads, which costs far more than it
    # saves on a shared machine.
    for start in range(0, blocks.shape[0], _MATMUL_ROWS):
        chunk = blocks[start : start + _MATMUL_ROWS]
        chunk[...] = chunk @ zeta
    for i in range(low, n):
        view = rows.reshape(rows.shape[0], -1, 2, 1 << i)
        target, source = (
            (view[:, :, 0, :], view[:, :, 1, :])
            if superset
            else (
                view[:, :, 1, :],
                view[:, :, 0, :],
            )
        )
        if inverse:
            np.subtract(target, source, out=target)
        else:
            np.add(target, source, out=target)


_enabled = [os.environ.get("TBMAP_NUMBA", "1") != "0"]


def set_numba(enabled: bool) -> bool:
    """Use (or stop using) the numba kernels when installed; return the previous setting."""
    previous = _enabled[0]
    _enabled[0] = enabled
    return previous


def numba_installed() -> bool:
    """Return whether numba can be imported (whether or not it is in use)."""
    return _compiled_transform() is not None


def _numba_kernel() -> Callable[..., Any] | None:
    return _compiled_transform() if _enabled[0] else None


@functools.cache
def _compiled_transform() -> Callable[..., Any] | None:
    if importlib.util.find_spec("numba") is None:
        return None
    import numba  # optional accelerator, imported on first use

    @numba.njit(cache=True, nogil=True, inline="always")
    def one_pass(v: Any, start: int, stop: int, h: int, superset: bool, inverse: bool) -> None:
        # Four loops, not one with branches inside: each one vectorises.
        for base in range(start, stop, 2 * h):
            if superset and not inverse:
                for j in range(base, base + h):
                    v[j] += v[j + h]
            elif superset:
                for j in range(base, base + h):
                    v[j] -= v[j + h]
            elif not inverse:
                for j in range(base, base + h):
                    v[j + h] += v[j]
            else:
                for j in range(base, base + h):
                    v[j + h] -= v[j]

    @numba.njit(cache=True, nogil=True)
    def kernel(rows: Any, n: int, superset: bool, inverse: bool, block_bits: int) -> None:
        size = 1 << n
        block = 1 << min(block_bits, n)
        for r in range(rows.shape[0]):
            v = rows[r]
            # The low bits block by block, inside the cache; then the high bits.
            for start in range(0, size, block):
                h = 1
                while h < block:
                    one_pass(v, start, start + block, h, superset, inverse)
                    h *= 2
            h = block
            while h < size:
                one_pass(v, 0, size, h, superset, inverse)
                h *= 2

    return kernel


def numba_available() -> bool:
    """Return whether the numba kernel is in use for long vectors."""
    return _numba_kernel() is not None


def transform_rows(
    rows: NDArray[np.float64], n: int, *, superset: bool, inverse: bool, backend: str = "auto"
) -> None:
    """Transform each row of a C-contiguous (R, 2**n) array in place.

    ``backend`` is ``"auto"`` (numba for long rows when available), ``"numpy"`` or
    ``"numba"`` (raises ``RuntimeError`` when numba is not installed).
    """
    if backend == "numba":
        kernel = _compiled_transform()  # asked for by name: used even when switched off
    else:
        kernel = _numba_kernel() if backend == "auto" else None
    if backend == "numba" and kernel is None:
        msg = "the numba backend was asked for but numba is not installed"
        raise RuntimeError(msg)
    if kernel is not None and (backend == "numba" or rows.shape[1] >= NUMBA_MIN_SIZE):
        kernel(rows, n, superset, inverse, _BLOCK_BITS)
    else:
        _numpy_rows(rows, n, superset, inverse)


def _numba_sparse() -> Callable[..., Any] | None:
    return _compiled_sparse() if _numba_kernel() is not None else None


@functools.cache
def _compiled_sparse() -> Callable[..., Any] | None:
    if _compiled_transform() is None:
        return None
    import numba

    @numba.njit(cache=True, nogil=True)
    def kernel(
        masks: Any, values: Any, offsets: Any, limits: Any, scratch: Any, seen: Any
    ) -> tuple[Any, Any, int]:
        # Operand i is masks[offsets[i]:offsets[i + 1]]. Step i runs while the number of
        # pairs is at most limits[i]; equal sets are summed in the dense ``scratch``.
        current_m = masks[offsets[0] : offsets[1]].copy()
        current_v = values[offsets[0] : offsets[1]].copy()
        count = offsets.size - 1
        for i in range(1, count):
            other_m = masks[offsets[i] : offsets[i + 1]]
            other_v = values[offsets[i] : offsets[i + 1]]
            pairs = current_m.size * other_m.size
            if pairs > limits[i]:
                return current_m, current_v, i
            if 8 * pairs < scratch.size:
                # Few pairs for a large frame: sort them (the dense scratch would miss
                # the cache on every pair).
                all_sets = np.empty(pairs, dtype=np.int64)
                all_products = np.empty(pairs, dtype=np.float64)
                t = 0
                for x in range(current_m.size):
                    for y in range(other_m.size):
                        all_sets[t] = current_m[x] & other_m[y]
                        all_products[t] = current_v[x] * other_v[y]
                        t += 1
                order = np.argsort(all_sets, kind="mergesort")
                sets = np.empty(pairs, dtype=np.int64)
                sums = np.empty(pairs, dtype=np.float64)
                kept = -1
                previous = -1
                for j in range(pairs):
                    c = all_sets[order[j]]
                    if c != previous:
                        kept += 1
                        sets[kept] = c
                        sums[kept] = 0.0
                        previous = c
                    sums[kept] += all_products[order[j]]
                kept += 1
                # Drop sums that underflowed to zero, as the other branch does.
                nonzero = 0
                for j in range(kept):
                    if sums[j] > 0.0:
                        sets[nonzero] = sets[j]
                        sums[nonzero] = sums[j]
                        nonzero += 1
                current_m = sets[:nonzero].copy()
                current_v = sums[:nonzero].copy()
                continue
            touched = np.empty(pairs, dtype=np.int64)
            t = 0
            for x in range(current_m.size):
                a = current_m[x]
                va = current_v[x]
                for y in range(other_m.size):
                    c = a & other_m[y]
                    if not seen[c]:
                        seen[c] = True
                        touched[t] = c
                        t += 1
                    scratch[c] += va * other_v[y]
            sets = np.sort(touched[:t])
            sums = np.empty(t, dtype=np.float64)
            kept = 0
            for j in range(t):
                c = sets[j]
                if scratch[c] > 0.0:
                    sets[kept] = c
                    sums[kept] = scratch[c]
                    kept += 1
                scratch[c] = 0.0
                seen[c] = False
            current_m = sets[:kept].copy()
            current_v = sums[:kept].copy()
        return current_m, current_v, count

    return kernel


_local = threading.local()


def _scratch(n: int) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Per-thread zeroed accumulators of 2**n entries, kept between calls (the kernel
    leaves them zeroed), so that their pages are not faulted in again on every call."""
    cache: dict[int, tuple[NDArray[np.float64], NDArray[np.bool_]]] = _local.__dict__.setdefault(
        "scratch", {}
    )
    if n not in cache:
        cache[n] = (np.zeros(1 << n), np.zeros(1 << n, dtype=np.bool_))
    return cache[n]


def sparse_steps(
    operands: list[tuple[NDArray[np.uint64], NDArray[np.float64]]],
    n: int,
    limits: NDArray[np.int64],
) -> tuple[NDArray[np.uint64], NDArray[np.float64], int] | None:
    """Run the sparse conjunctive steps in the numba kernel; None without numba.

    Step ``i`` (combining the result so far with ``operands[i]``) runs while its number of
    pairs of focal sets is at most ``limits[i]``; returns the result so far and the index
    of the first operand not combined. Needs n <= 22 (a dense scratch of 2**n floats).
    """
    kernel = _numba_sparse()
    if kernel is None or n > 22:
        return None
    sizes = np.array([len(m) for m, _ in operands], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    masks = np.concatenate([m.view(np.int64) for m, _ in operands])
    values = np.concatenate([v for _, v in operands])
    scratch, seen = _scratch(n)
    result_m, result_v, done = kernel(masks, values, offsets, limits, scratch, seen)
    return result_m.view(np.uint64), result_v, int(done)
