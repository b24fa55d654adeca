"""Read and write ROS 2 bags of laser scans through ``rosbags`` (the optional extra ``ros``).

Reading takes ``sensor_msgs/msg/LaserScan`` messages and gives each scan the pose found
at its header stamp: position from ``nav_msgs/msg/Odometry``, heading from
``sensor_msgs/msg/Imu`` when the bag has it (or ``heading="odometry"``), else from the
odometry; poses are interpolated linearly between messages (heading unwrapped) and held
at the ends. Ray ``i`` is at ``angle_min + i * angle_increment`` in the laser's frame,
taken as the robot's body frame. A range that is not finite, below ``range_min`` or above
``range_max`` is not valid (REP 117: ``+inf`` means no return).

Writing makes a bag of ``LaserScan`` (topic ``/scan``) and ``Odometry`` (``/odom``, one
message at each scan's stamp with the scan's pose), in sqlite3 or mcap storage.

Both storages of rosbag2 are read: a bag directory (``metadata.yaml`` + ``.db3`` or
``.mcap``) or a bare ``.db3``/``.mcap`` file.

LaserScan holds float32 values, so ranges and the angle fields come back rounded to
float32; times come back to the nanosecond.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from tbmap.errors import DependencyError, ScanError
from tbmap.io.carmen import DEFAULT_MAX_RANGE_M
from tbmap.scan import Pose, Scan

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = [
    "IMU_TYPE",
    "LASER_SCAN_TYPE",
    "ODOMETRY_TYPE",
    "RosbagLog",
    "RosbagReport",
    "read_rosbag",
    "write_rosbag",
]

logger = logging.getLogger(__name__)
logger.addHandler(logging.NullHandler())

LASER_SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
IMU_TYPE = "sensor_msgs/msg/Imu"

Storage = Literal["sqlite3", "mcap"]
HeadingSource = Literal["auto", "imu", "odometry"]


@dataclass(frozen=True, slots=True)
class RosbagReport:
    """What the bag reader met.

    Attributes
    ----------
    source : str
        The bag's path.
    scan_topic : str
        The LaserScan topic read.
    odometry_topic, imu_topic : str or None
        The topics poses came from (None when absent or unused).
    heading_source : str
        ``"imu"``, ``"odometry"`` or ``"none"`` (heading 0).
    scans, odometry, imu : int
        Messages read per kind.
    readings, max_range_readings, invalid_readings : int
        Range readings; those beyond ``range_max`` or infinite; those below
        ``range_min`` or NaN.
    """

    source: str
    scan_topic: str
    odometry_topic: str | None
    imu_topic: str | None
    heading_source: str
    scans: int
    odometry: int
    imu: int
    readings: int
    max_range_readings: int
    invalid_readings: int

    def summary(self) -> str:
        """Return a one-line summary."""
        return (
            f"{self.source}: {self.scans} scans on {self.scan_topic}, heading from "
            f"{self.heading_source}, {self.readings} readings ({self.max_range_readings} "
            f"no return, {self.invalid_readings} invalid)"
        )


@dataclass(frozen=True, slots=True)
class RosbagLog:
    """The scans of a bag, with their poses, and the report."""

    scans: tuple[Scan, ...]
    report: RosbagReport


def _typestore() -> Typestore:
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:  # pragma: no cover - the dev extra installs rosbags
        msg = "ROS 2 bags need the optional extra 'ros': pip install 'tbmap[ros]'"
        raise DependencyError(msg) from exc
    return get_typestore(Stores.ROS2_HUMBLE)


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _stamp_s(header: Any) -> float:
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def _pick_topic(
    topics: dict[str, str], msgtype: str, wanted: str | None, *, required: bool
) -> str | None:
    if wanted is not None:
        if topics.get(wanted) != msgtype:
            found = topics.get(wanted, "absent")
            msg = f"topic {wanted!r} is not {msgtype} (found: {found})"
            raise ScanError(msg)
        return wanted
    candidates = sorted(topic for topic, kind in topics.items() if kind == msgtype)
    if len(candidates) > 1:
        msg = f"several {msgtype} topics {candidates}: choose one"
        raise ScanError(msg)
    if not candidates:
        if required:
            msg = f"no {msgtype} topic in the bag (topics: {sorted(topics)})"
            raise ScanError(msg)
        return None
    return candidates[0]


def _interpolate(
    times: NDArray[np.float64], values: NDArray[np.float64], at: NDArray[np.float64]
) -> NDArray[np.float64]:
    order = np.argsort(times, kind="stable")
    result: NDArray[np.float64] = np.interp(at, times[order], values[order])
    return result


def read_rosbag(
    path: str | Path,
    *,
    scan_topic: str | None = None,
    odometry_topic: str | None = None,
    imu_topic: str | None = None,
    heading: HeadingSource = "auto",
    max_scans: int | None = None,
) -> RosbagLog:
    """Read the laser scans of a ROS 2 bag (sqlite3 or mcap) with their poses.

    Parameters
    ----------
    path : str or Path
        A bag directory, or a bare ``.db3`` / ``.mcap`` file.
    scan_topic, odometry_topic, imu_topic : str, optional
        Topics to read; by default the only one of each type (an error if several).
    heading : {"auto", "imu", "odometry"}
        Where the heading comes from: ``"auto"`` takes the IMU when the bag has one,
        else the odometry.
    max_scans : int, optional
        Read at most this many scans.

    Returns
    -------
    RosbagLog
        Scans in stamp order, robot 0; ``ranges_m`` is ``+inf`` where not valid.

    Raises
    ------
    ScanError
        No LaserScan topic, an ambiguous or wrong topic, a missing heading source, or a
        bag that cannot be read.
    DependencyError
        When ``rosbags`` is not installed.
    """
    if heading not in ("auto", "imu", "odometry"):
        msg = f"heading must be 'auto', 'imu' or 'odometry', got {heading!r}"
        raise ScanError(msg)
    typestore = _typestore()
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.serde import SerdeError

    path = Path(path)
    if not path.exists():
        msg = f"{path}: no such bag"
        raise ScanError(msg)
    scans_raw: list[Any] = []
    odometry: list[tuple[float, float, float, float]] = []
    imu: list[tuple[float, float]] = []
    try:
        with Reader(path) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            scan_t = _pick_topic(topics, LASER_SCAN_TYPE, scan_topic, required=True)
            odom_t = _pick_topic(topics, ODOMETRY_TYPE, odometry_topic, required=False)
            imu_t = _pick_topic(topics, IMU_TYPE, imu_topic, required=heading == "imu")
            if heading == "odometry":
                imu_t = None
                if odom_t is None:
                    msg = f"no {ODOMETRY_TYPE} topic for the heading"
                    raise ScanError(msg)
            wanted = [c for c in reader.connections if c.topic in {scan_t, odom_t, imu_t}]
            for connection, _, raw in reader.messages(connections=wanted):
                message: Any = typestore.deserialize_cdr(raw, connection.msgtype)
                if connection.topic == scan_t:
                    if max_scans is None or len(scans_raw) < max_scans:
                        scans_raw.append(message)
                elif connection.topic == odom_t:
                    p = message.pose.pose
                    odometry.append(
                        (_stamp_s(message.header), p.position.x, p.position.y, _yaw(p.orientation))
                    )
                else:
                    imu.append((_stamp_s(message.header), _yaw(message.orientation)))
    except (ReaderError, SerdeError, KeyError) as exc:
        msg = f"{path}: cannot read the bag: {exc}"
        raise ScanError(msg) from exc
    assert scan_t is not None
    heading_source = "imu" if imu else ("odometry" if odometry else "none")
    scans, counts = _scans(scans_raw, odometry, imu)
    report = RosbagReport(
        source=str(path),
        scan_topic=scan_t,
        odometry_topic=odom_t,
        imu_topic=imu_t if imu else None,
        heading_source=heading_source,
        scans=len(scans),
        odometry=len(odometry),
        imu=len(imu),
        readings=counts[0],
        max_range_readings=counts[1],
        invalid_readings=counts[2],
    )
    logger.debug("%s", report.summary())
    return RosbagLog(scans, report)


def _scans(
    messages: Sequence[Any],
    odometry: Sequence[tuple[float, float, float, float]],
    imu: Sequence[tuple[float, float]],
) -> tuple[tuple[Scan, ...], tuple[int, int, int]]:
    times = np.array([_stamp_s(m.header) for m in messages], dtype=np.float64)
    order = np.argsort(times, kind="stable")
    times = times[order]
    x = np.zeros(times.size)
    y = np.zeros(times.size)
    yaw = np.zeros(times.size)
    if odometry:
        table = np.array(odometry, dtype=np.float64)
        x = _interpolate(table[:, 0], table[:, 1], times)
        y = _interpolate(table[:, 0], table[:, 2], times)
        yaw = _interpolate(table[:, 0], np.unwrap(table[:, 3]), times)
    if imu:
        table = np.array(imu, dtype=np.float64)
        yaw = _interpolate(table[:, 0], np.unwrap(table[:, 1]), times)
    yaw = np.arctan2(np.sin(yaw), np.cos(yaw))
    scans: list[Scan] = []
    readings = no_return = invalid_total = 0
    for k, index in enumerate(order):
        message = messages[int(index)]
        ranges = np.asarray(message.ranges, dtype=np.float64)
        n = ranges.size
        step = float(message.angle_increment)
        angles = np.float64(message.angle_min) + np.arange(n, dtype=np.float64) * step
        with np.errstate(invalid="ignore"):
            invalid = np.isnan(ranges) | (ranges < float(message.range_min))
            beyond = ~invalid & (~np.isfinite(ranges) | (ranges > float(message.range_max)))
        valid = ~(invalid | beyond)
        readings += n
        no_return += int(beyond.sum())
        invalid_total += int(invalid.sum())
        pose = Pose(float(x[k]), float(y[k]), float(yaw[k]))
        scans.append(Scan(float(times[k]), pose, angles, np.where(valid, ranges, np.inf), valid))
    return tuple(scans), (readings, no_return, invalid_total)


def _uniform_angles(scan: Scan) -> tuple[float, float]:
    angles = scan.angles_rad
    if angles.size == 0:
        msg = f"scan at {scan.time_s} s has no rays"
        raise ScanError(msg)
    if angles.size == 1:
        return float(angles[0]), 0.0
    steps = np.diff(angles)
    step = float(np.mean(steps))
    if not np.allclose(steps, step, rtol=0.0, atol=1e-9):
        msg = f"scan at {scan.time_s} s: rays are not evenly spaced, LaserScan needs that"
        raise ScanError(msg)
    return float(angles[0]), step


def _time_msg(typestore: Typestore, time_s: float) -> tuple[Any, int]:
    nanoseconds = round(time_s * 1e9)
    if nanoseconds < 0:
        msg = f"a bag cannot hold negative times, got {time_s} s"
        raise ScanError(msg)
    sec, nanosec = divmod(nanoseconds, 1_000_000_000)
    time_cls = typestore.types["builtin_interfaces/msg/Time"]
    return time_cls(sec=sec, nanosec=nanosec), nanoseconds


def write_rosbag(
    path: str | Path,
    scans: Iterable[Scan],
    *,
    storage: Storage = "sqlite3",
    scan_topic: str = "/scan",
    odometry_topic: str = "/odom",
    laser_frame: str = "laser",
    odometry_frame: str = "odom",
    range_max_m: float = DEFAULT_MAX_RANGE_M,
) -> int:
    """Write scans and their poses as a ROS 2 bag: LaserScan and Odometry messages.

    Parameters
    ----------
    path : str or Path
        The bag directory to create; it must not exist.
    scans : iterable of Scan
        Scans with evenly spaced rays, in time order, times >= 0. Readings that are not
        valid are written as ``+inf`` (no return).
    storage : {"sqlite3", "mcap"}
        rosbag2 storage plugin.
    scan_topic, odometry_topic : str
        Topic names.
    laser_frame, odometry_frame : str
        ``frame_id`` of the scans and of the odometry (child frame ``base_link``).
    range_max_m : float
        The scans' ``range_max``.

    Returns
    -------
    int
        Number of scans written.

    Raises
    ------
    ScanError
        Unevenly spaced rays, negative times, an existing path, or a bad storage name.
    DependencyError
        When ``rosbags`` is not installed.
    """
    typestore = _typestore()
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.errors import WriterError

    plugins = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
    if storage not in plugins:
        msg = f"storage must be 'sqlite3' or 'mcap', got {storage!r}"
        raise ScanError(msg)
    types = typestore.types
    header_cls = types["std_msgs/msg/Header"]
    scan_cls = types[LASER_SCAN_TYPE]
    odom_cls = types[ODOMETRY_TYPE]
    pose_cov = types["geometry_msgs/msg/PoseWithCovariance"]
    twist_cov = types["geometry_msgs/msg/TwistWithCovariance"]
    pose_cls = types["geometry_msgs/msg/Pose"]
    twist_cls = types["geometry_msgs/msg/Twist"]
    point_cls = types["geometry_msgs/msg/Point"]
    vector_cls = types["geometry_msgs/msg/Vector3"]
    quaternion_cls = types["geometry_msgs/msg/Quaternion"]
    covariance = np.zeros(36, dtype=np.float64)
    zero = vector_cls(x=0.0, y=0.0, z=0.0)
    count = 0
    try:
        with Writer(Path(path), version=9, storage_plugin=plugins[storage]) as writer:
            scan_conn = writer.add_connection(scan_topic, LASER_SCAN_TYPE, typestore=typestore)
            odom_conn = writer.add_connection(odometry_topic, ODOMETRY_TYPE, typestore=typestore)
            for scan in scans:
                angle_min, step = _uniform_angles(scan)
                stamp, nanoseconds = _time_msg(typestore, scan.time_s)
                ranges = np.where(scan.valid, scan.ranges_m, np.inf).astype(np.float32)
                laser = scan_cls(
                    header=header_cls(stamp=stamp, frame_id=laser_frame),
                    angle_min=angle_min,
                    angle_max=angle_min + step * (scan.angles_rad.size - 1),
                    angle_increment=step,
                    time_increment=0.0,
                    scan_time=0.0,
                    range_min=0.0,
                    range_max=range_max_m,
                    ranges=ranges,
                    intensities=np.zeros(0, dtype=np.float32),
                )
                half = 0.5 * scan.pose.heading_rad
                odometry = odom_cls(
                    header=header_cls(stamp=stamp, frame_id=odometry_frame),
                    child_frame_id="base_link",
                    pose=pose_cov(
                        pose=pose_cls(
                            position=point_cls(x=scan.pose.x_m, y=scan.pose.y_m, z=0.0),
                            orientation=quaternion_cls(
                                x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)
                            ),
                        ),
                        covariance=covariance,
                    ),
                    twist=twist_cov(
                        twist=twist_cls(linear=zero, angular=zero), covariance=covariance
                    ),
                )
                writer.write(
                    scan_conn, nanoseconds, typestore.serialize_cdr(laser, LASER_SCAN_TYPE)
                )
                writer.write(
                    odom_conn, nanoseconds, typestore.serialize_cdr(odometry, ODOMETRY_TYPE)
                )
                count += 1
    except WriterError as exc:
        msg = f"{path}: cannot write the bag: {exc}"
        raise ScanError(msg) from exc
    return count
