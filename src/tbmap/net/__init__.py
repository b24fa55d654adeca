"""Robots as separate processes over a real network: signed messages, a robot's loop, Zenoh.

:mod:`tbmap.net.messages` is the wire format and its checks; :mod:`tbmap.net.robot` one
robot's loop over any :class:`~tbmap.net.robot.Transport`; :mod:`tbmap.net.zenoh` the
Zenoh transport (the optional extra ``net``); :mod:`tbmap.net.team` starts a team of robot
processes on loopback.
"""

from __future__ import annotations

import logging

from tbmap.net.messages import (
    KEY_ENV,
    REASONS,
    VERSION,
    BbaMessage,
    Phase,
    Received,
    Verifier,
    load_team_key,
    sign,
)

__all__ = [
    "KEY_ENV",
    "REASONS",
    "VERSION",
    "BbaMessage",
    "Phase",
    "Received",
    "Verifier",
    "load_team_key",
    "sign",
]

logging.getLogger(__name__).addHandler(logging.NullHandler())
