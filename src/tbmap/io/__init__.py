"""Real logs: CARMEN and ROS 2 bag readers, sensor emulation and replay through the pipeline.

:func:`read_carmen` and :func:`read_rosbag` turn a log into :class:`~tbmap.scan.Scan`
records, the ones the simulator makes; :func:`write_rosbag` writes scans as a ROS 2 bag.
:func:`virtual_team` cuts one laser's view into complementary sectors, one per virtual
robot, with the laser itself or the paper's 5-ray infrared array (:func:`emulate_ir5`).
"""

from __future__ import annotations

from tbmap.io.carmen import (
    DEFAULT_MAX_RANGE_M,
    CarmenLog,
    CarmenReport,
    MalformedLine,
    Odometry,
    carmen_beam_angles,
    parse_carmen,
    read_carmen,
)
from tbmap.io.logs import LogFormat, LogScans, guess_format, read_log
from tbmap.io.rosbag import RosbagLog, RosbagReport, read_rosbag, write_rosbag
from tbmap.io.sensors import (
    IR_ANGLES_RAD,
    IrParams,
    emulate_ir5,
    emulate_laser,
    sector_bounds,
    virtual_team,
)

__all__ = [
    "DEFAULT_MAX_RANGE_M",
    "IR_ANGLES_RAD",
    "CarmenLog",
    "CarmenReport",
    "IrParams",
    "LogFormat",
    "LogScans",
    "MalformedLine",
    "Odometry",
    "RosbagLog",
    "RosbagReport",
    "carmen_beam_angles",
    "emulate_ir5",
    "emulate_laser",
    "guess_format",
    "parse_carmen",
    "read_carmen",
    "read_log",
    "read_rosbag",
    "sector_bounds",
    "virtual_team",
    "write_rosbag",
]
