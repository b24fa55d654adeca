"""The fast Möbius transform's backends agree with each other and with the definition."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from tbmap.belief import subset_sum, superset_sum
from tbmap.belief._kernels import numba_installed


def _reference(v: np.ndarray, superset: bool) -> np.ndarray:
    size = v.shape[-1]
    out = np.zeros(size)
    for a in range(size):
        for b in range(size):
            if (a & b == a) if superset else (a & b == b):
                out[a] += v[b]
    return out


BACKENDS = [
    "numpy",
    pytest.param(
        "numba",
        marks=pytest.mark.skipif(
            not numba_installed(), reason="numba, the optional accelerator, is not installed"
        ),
    ),
]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n", [1, 2, 4, 5, 7])
def test_transforms_and_inverses(backend: str, n: int) -> None:
    v = np.random.default_rng(n).random(1 << n)
    for function, superset in ((superset_sum, True), (subset_sum, False)):
        forward = function(v, backend=backend)
        assert_allclose(forward, _reference(v, superset), rtol=1e-12)
        assert_allclose(function(forward, inverse=True, backend=backend), v, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_rows_are_transformed_independently(backend: str) -> None:
    rows = np.random.default_rng(0).random((3, 1 << 14))
    together = superset_sum(rows, backend=backend)
    for i in range(3):
        assert_allclose(together[i], superset_sum(rows[i], backend="numpy"), rtol=1e-12)


def test_bad_vectors_raise() -> None:
    with pytest.raises(ValueError, match="2\\*\\*n"):
        superset_sum(np.zeros(6))
