"""The wire format's checks: every rejection reason, no network needed."""

from __future__ import annotations

from pathlib import Path

import msgspec
import pytest

from tbmap.belief import MassFunction
from tbmap.errors import TeamKeyError
from tbmap.fusion.messages import frame_id
from tbmap.net.messages import (
    KEY_ENV,
    MAC_BYTES,
    VERSION,
    BbaMessage,
    Phase,
    Verifier,
    load_team_key,
    sign,
    step_two_frame,
)
from tbmap.patterns import default_library

KEY = b"team-key"
TYPES = default_library().frame("type")
ORIENTED = default_library().frame("oriented")


def message(**changes: object) -> BbaMessage:
    fields: dict[str, object] = {
        "version": VERSION,
        "team": "red",
        "robot": 1,
        "seq": 4,
        "step": 1,
        "phase": Phase.TYPE,
        "time_s": 3.0,
        "frame": frame_id(TYPES),
        "focal": [(0b00011, 0.6), (TYPES.full, 0.4)],
    }
    fields.update(changes)
    return BbaMessage(**fields)  # type: ignore[arg-type]


def verifier() -> Verifier:
    return Verifier(key=KEY, team="red", count=2, staleness_s=5.0)


def test_a_good_message_is_accepted_with_its_mass() -> None:
    v = verifier()
    received = v.check(sign(message(), KEY), now_s=3.0)
    assert received is not None
    assert received.robot == 1
    assert received.mass == MassFunction(TYPES, {0b00011: 0.6, TYPES.full: 0.4})
    assert v.total_rejected == 0
    assert not v.rejected


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (sign(message(), b"another key"), "mac"),
        (b"garbage bytes that are long enough to carry a mac tag.....", "mac"),
        (b"short", "malformed"),
        (b"", "malformed"),
        (sign(message(version=VERSION + 1), KEY), "version"),
        (sign(message(team="blue"), KEY), "team"),
        (sign(message(robot=2), KEY), "robot"),
        (sign(message(frame=frame_id(TYPES) ^ 1), KEY), "frame"),
        (sign(message(phase=Phase.ORIENTED), KEY), "frame"),
        (sign(message(focal=[(1, 1.0), (2, 1.0)]), KEY), "mass"),
        (sign(message(focal=[(1, 0.5)]), KEY), "mass"),
        (sign(message(focal=[(1, 1.5), (2, -0.5)]), KEY), "mass"),
        (sign(message(focal=[(1 << 5, 1.0)]), KEY), "mass"),
        (sign(message(focal=[(1, 0.5), (1, 0.5)]), KEY), "mass"),
        (sign(message(focal=[(1, float("nan"))]), KEY), "mass"),
        (sign(message(time_s=-2.5), KEY), "stale"),
        (sign(message(time_s=float("inf")), KEY), "stale"),
    ],
)
def test_every_bad_message_is_rejected_and_counted(data: bytes, reason: str) -> None:
    v = verifier()
    assert v.check(data, now_s=3.0) is None
    assert dict(v.rejected) == {reason: 1}
    assert v.total_rejected == 1


def test_malformed_bytes_under_a_valid_mac_are_rejected() -> None:
    import hashlib
    import hmac

    body = msgspec.msgpack.encode([1, "red"])
    data = body + hmac.new(KEY, body, hashlib.sha256).digest()
    v = verifier()
    assert v.check(data, now_s=0.0) is None
    assert dict(v.rejected) == {"malformed": 1}


def test_a_tampered_byte_fails_the_mac() -> None:
    data = bytearray(sign(message(), KEY))
    data[-MAC_BYTES - 1] ^= 0x01
    v = verifier()
    assert v.check(bytes(data), now_s=3.0) is None
    assert dict(v.rejected) == {"mac": 1}


def test_a_copy_is_a_duplicate_and_a_reused_sequence_number_a_repeat() -> None:
    v = verifier()
    assert v.check(sign(message(), KEY), now_s=3.0) is not None
    assert v.check(sign(message(), KEY), now_s=3.0) is None
    assert v.check(sign(message(focal=[(TYPES.full, 1.0)]), KEY), now_s=3.0) is None
    assert dict(v.rejected) == {"duplicate": 1, "repeat": 1}
    assert v.total_rejected == 1  # a harmless copy is not counted as an attack
    # the same sequence number from another robot is its own
    assert v.check(sign(message(robot=0), KEY), now_s=3.0) is not None


def test_the_staleness_window_is_relative_to_the_receiver_time() -> None:
    v = verifier()
    assert v.check(sign(message(seq=1, time_s=1.0), KEY), now_s=6.0) is not None
    assert v.check(sign(message(seq=2, time_s=0.9), KEY), now_s=6.0) is None
    assert dict(v.rejected) == {"stale": 1}


def test_step_two_and_oriented_frames_are_known() -> None:
    v = verifier()
    frame = step_two_frame(["O", "T"])
    ok = message(phase=Phase.STEP_TWO, seq=5, frame=frame_id(frame), focal=[(frame.full, 1.0)])
    assert v.check(sign(ok, KEY), now_s=3.0) is not None
    joint = message(
        phase=Phase.ORIENTED, seq=3, frame=frame_id(ORIENTED), focal=[(ORIENTED.full, 1.0)]
    )
    assert v.check(sign(joint, KEY), now_s=3.0) is not None


def test_the_verifier_checks_its_settings() -> None:
    with pytest.raises(TeamKeyError):
        Verifier(key=b"", team="red", count=2)
    with pytest.raises(ValueError, match="staleness_s"):
        Verifier(key=KEY, team="red", count=2, staleness_s=float("nan"))


def test_the_team_key_comes_from_the_file_first(tmp_path: Path) -> None:
    path = tmp_path / "key"
    path.write_bytes(b"from-file\n")
    assert load_team_key(path, environ={KEY_ENV: "from-env"}) == b"from-file"
    assert load_team_key(None, environ={KEY_ENV: "from-env"}) == b"from-env"
    with pytest.raises(TeamKeyError, match="cannot read"):
        load_team_key(tmp_path / "missing", environ={})
    (tmp_path / "empty").write_bytes(b"\n")
    with pytest.raises(TeamKeyError, match="empty"):
        load_team_key(tmp_path / "empty", environ={})
    with pytest.raises(TeamKeyError, match="no team key"):
        load_team_key(None, environ={KEY_ENV: ""})
