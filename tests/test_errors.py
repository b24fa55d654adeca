"""The error hierarchy: every error exported, every one a TbmapError."""

from __future__ import annotations

import inspect

from tbmap import errors


def test_every_error_is_exported_and_a_tbmap_error() -> None:
    classes = {
        name
        for name, value in vars(errors).items()
        if inspect.isclass(value)
        and issubclass(value, Exception)
        and value.__module__ == errors.__name__
    }
    assert classes == set(errors.__all__)
    assert all(issubclass(getattr(errors, name), errors.TbmapError) for name in classes)
