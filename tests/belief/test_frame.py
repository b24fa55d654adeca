"""Frames: names, bitmasks and validation."""

from __future__ import annotations

import pytest

from tbmap.belief import Frame
from tbmap.errors import InvalidFrameError


def test_masks_follow_element_order() -> None:
    frame = Frame(["a", "b", "c"])
    assert frame.mask(["c", "a"]) == 0b101
    assert frame.mask("b") == 0b010
    assert frame.names(0b110) == ("b", "c")
    assert frame.full == 0b111
    assert frame.format(0) == "{}"


def test_frames_are_equal_by_names() -> None:
    assert Frame(["a", "b"]) == Frame(("a", "b"))
    assert Frame(["a", "b"]) != Frame(["b", "a"])
    assert len({Frame(["a", "b"]), Frame(["a", "b"])}) == 1


@pytest.mark.parametrize(
    ("names", "match"),
    [
        ([], "1 to 64"),
        ([f"e{i}" for i in range(65)], "1 to 64"),
        (["a", "a"], "twice"),
        (["a b"], "invalid name"),
        ([""], "invalid name"),
        ([3], "must be a string"),
        ("ab", "single string"),
    ],
)
def test_invalid_frames_raise(names: object, match: str) -> None:
    with pytest.raises(InvalidFrameError, match=match):
        Frame(names)  # type: ignore[arg-type]


def test_unknown_names_and_masks_outside_the_frame_raise() -> None:
    frame = Frame(["a", "b"])
    with pytest.raises(InvalidFrameError, match="not an element"):
        frame.mask(["z"])
    with pytest.raises(InvalidFrameError, match="not a subset"):
        frame.mask(4)


def test_frame_is_immutable() -> None:
    frame = Frame(["a"])
    with pytest.raises(AttributeError):
        frame._names = ("b",)  # type: ignore[misc]
