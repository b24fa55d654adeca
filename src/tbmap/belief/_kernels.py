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
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["NUMBA_MIN_SIZE", "numba_available", "transform_rows"]

NUMBA_MIN_SIZE = 1 << 12
"""Shorter vectors take the numpy path: the compiled kernel would not pay its call cost."""

_LOW_BITS = 4  # bits done by one (2**b x 2**b) matrix product on the numpy path
_BLOCK_BITS = 13  # the numba kernel's cache block: 2**13 float64 = 64 KiB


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
    blocks[...] = blocks @ _zeta(low, superset, inverse)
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


@functools.cache
def _numba_kernel() -> Callable[..., Any] | None:
    if os.environ.get("TBMAP_NUMBA", "1") == "0" or importlib.util.find_spec("numba") is None:
        return None
    import numba  # optional accelerator, imported on first use

    @numba.njit(cache=True, nogil=True)
    def kernel(rows: Any, n: int, superset: bool, inverse: bool, block_bits: int) -> None:
        size = 1 << n
        sign = -1.0 if inverse else 1.0
        block = 1 << min(block_bits, n)
        for r in range(rows.shape[0]):
            v = rows[r]
            for start in range(0, size, block):
                h = 1
                while h < block:
                    for base in range(start, start + block, 2 * h):
                        for j in range(base, base + h):
                            if superset:
                                v[j] += sign * v[j + h]
                            else:
                                v[j + h] += sign * v[j]
                    h *= 2
            h = block
            while h < size:
                for base in range(0, size, 2 * h):
                    for j in range(base, base + h):
                        if superset:
                            v[j] += sign * v[j + h]
                        else:
                            v[j + h] += sign * v[j]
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
    kernel = _numba_kernel() if backend != "numpy" else None
    if backend == "numba" and kernel is None:
        msg = "the numba backend was asked for but numba is not installed"
        raise RuntimeError(msg)
    if kernel is not None and (backend == "numba" or rows.shape[1] >= NUMBA_MIN_SIZE):
        kernel(rows, n, superset, inverse, _BLOCK_BITS)
    else:
        _numpy_rows(rows, n, superset, inverse)
