"""The Zenoh transport: a robot publishes on ``tbmap/<team>/bba/<id>``, hears ``.../bba/*``.

Zenoh (``eclipse-zenoh``, the optional extra ``net``) runs peer to peer: each robot's
session listens on its own endpoints and connects to its teammates'. Multicast scouting
is off, so a session talks only to the endpoints it is given.
"""

from __future__ import annotations

import json
import queue
from collections.abc import Sequence
from typing import Any

from tbmap.errors import TbmapError

__all__ = ["ZenohTransport", "key_expression"]


def key_expression(team: str, robot: int | str) -> str:
    """Return the key a robot publishes on (``robot="*"``: every robot of the team).

    Examples
    --------
    >>> key_expression("red", 1), key_expression("red", "*")
    ('tbmap/red/bba/1', 'tbmap/red/bba/*')
    """
    if not team or any(c in team for c in "/*$?#"):
        msg = f"a team name is a non-empty key chunk without / * $ ? #, got {team!r}"
        raise TbmapError(msg)
    return f"tbmap/{team}/bba/{robot}"


class ZenohTransport:
    """A robot's Zenoh session: one publisher, one subscriber, an inbox queue.

    Parameters
    ----------
    team : str
    robot : int
    listen, connect : sequence of str
        Zenoh endpoints, e.g. ``tcp/127.0.0.1:7447``.
    """

    def __init__(
        self, *, team: str, robot: int, listen: Sequence[str], connect: Sequence[str]
    ) -> None:
        try:
            import zenoh
        except ImportError as exc:
            msg = "the Zenoh transport needs eclipse-zenoh: pip install 'tbmap[net]'"
            raise TbmapError(msg) from exc
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps("peer"))
        config.insert_json5("listen/endpoints", json.dumps(list(listen)))
        config.insert_json5("connect/endpoints", json.dumps(list(connect)))
        config.insert_json5("scouting/multicast/enabled", "false")
        self.inbox: queue.SimpleQueue[bytes] = queue.SimpleQueue()
        try:
            self._session: Any = zenoh.open(config)
        except zenoh.ZError as exc:
            msg = f"cannot open a Zenoh session (listen {list(listen)}): {exc}"
            raise TbmapError(msg) from exc
        inbox = self.inbox

        def on_sample(sample: Any) -> None:
            inbox.put(sample.payload.to_bytes())

        self._subscriber = self._session.declare_subscriber(key_expression(team, "*"), on_sample)
        self._publisher = self._session.declare_publisher(
            key_expression(team, robot), allowed_destination=zenoh.Locality.REMOTE
        )

    def publish(self, data: bytes) -> None:
        """Put ``data`` on this robot's key."""
        self._publisher.put(data)

    def receive(self, timeout_s: float) -> bytes | None:
        """Return the next message that arrived, waiting up to ``timeout_s``."""
        try:
            return self.inbox.get(timeout=max(timeout_s, 0.0))
        except queue.Empty:
            return None

    def close(self) -> None:
        """Undeclare and close the session."""
        self._session.close()
