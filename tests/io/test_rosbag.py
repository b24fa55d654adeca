"""ROS 2 bags through rosbags: written by the test, read back into identical records."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

from tbmap.cli import main
from tbmap.errors import ScanError
from tbmap.io import read_carmen, read_rosbag, write_rosbag
from tbmap.io.carmen import open_text
from tbmap.scan import Pose, Scan

STORAGES = ["sqlite3", "mcap"]


def float32_exact_scans() -> list[Scan]:
    """Scans whose every value survives LaserScan's float32 fields and nanosecond stamps."""
    angles = -1.5 + 0.25 * np.arange(13)  # multiples of 1/4: exact in float32
    rng = np.random.default_rng(7)
    scans = []
    for k in range(6):
        ranges = np.round(rng.uniform(0.2, 6.0, angles.size) * 64) / 64
        valid = rng.random(angles.size) > 0.2
        ranges = np.where(valid, ranges, np.inf)
        pose = Pose(0.5 * k, -0.25 * k, -3.0 + 1.1 * k)  # headings on both sides of pi
        scans.append(Scan(10.0 + 0.125 * k, pose, angles, ranges, valid))
    return scans


def assert_same_records(
    written: list[Scan], read: tuple[Scan, ...], *, heading_atol: float
) -> None:
    assert len(read) == len(written)
    for a, b in zip(written, read, strict=True):
        assert b.time_s == a.time_s
        assert (b.pose.x_m, b.pose.y_m) == (a.pose.x_m, a.pose.y_m)
        assert_allclose(b.pose.heading_rad, a.pose.heading_rad, rtol=0.0, atol=heading_atol)
        assert b.angles_rad.tolist() == a.angles_rad.tolist()
        assert b.ranges_m.tolist() == a.ranges_m.tolist()
        assert b.valid.tolist() == a.valid.tolist()
        assert b.robot == a.robot


@pytest.mark.parametrize("storage", STORAGES)
def test_bag_round_trip_gives_identical_records(tmp_path: Path, storage: str) -> None:
    scans = float32_exact_scans()
    bag = tmp_path / "bag"
    assert write_rosbag(bag, scans, storage=storage) == len(scans)  # type: ignore[arg-type]
    suffix = ".db3" if storage == "sqlite3" else ".mcap"
    assert any(p.suffix == suffix for p in bag.iterdir())
    log = read_rosbag(bag)
    # the heading passes through a quaternion: equal to the last bits of a double
    assert_same_records(scans, log.scans, heading_atol=1e-12)
    report = log.report
    assert (report.scan_topic, report.odometry_topic) == ("/scan", "/odom")
    assert report.heading_source == "odometry"
    assert report.scans == report.odometry == len(scans)
    assert report.max_range_readings == sum(int((~s.valid).sum()) for s in scans)
    assert report.invalid_readings == 0


def test_bare_storage_file_is_read(tmp_path: Path) -> None:
    scans = float32_exact_scans()
    write_rosbag(tmp_path / "bag", scans, storage="mcap")
    (storage_file,) = (tmp_path / "bag").glob("*.mcap")
    assert len(read_rosbag(storage_file).scans) == len(scans)


def test_carmen_log_round_trip_to_float32(tmp_path: Path, intel_log: Path) -> None:
    log = read_carmen(intel_log, max_scans=30)
    write_rosbag(tmp_path / "bag", log.scans)
    back = read_rosbag(tmp_path / "bag").scans
    assert len(back) == 30
    for a, b in zip(log.scans, back, strict=True):
        assert_allclose(b.time_s, a.time_s, rtol=0.0, atol=1e-6)  # nanosecond stamps
        assert_allclose(b.pose.heading_rad, a.pose.heading_rad, atol=1e-12)
        assert b.valid.tolist() == a.valid.tolist()
        # LaserScan holds float32: ranges and angles agree to float32's precision
        assert_allclose(b.ranges_m[b.valid], a.ranges_m[a.valid], rtol=1e-7)
        assert_allclose(b.angles_rad, a.angles_rad, atol=1e-6)


def _typestore_messages(tmp_path: Path, *, with_imu: bool, extra_scan_topic: bool = False) -> Path:
    """A bag as a ROS robot would record it: laser, odometry at its own rate, maybe an IMU."""
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    t = typestore.types
    time_cls, header = t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"]
    scan_type, odom_type, imu_type = (
        "sensor_msgs/msg/LaserScan",
        "nav_msgs/msg/Odometry",
        "sensor_msgs/msg/Imu",
    )
    vec, quat = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Quaternion"]

    def stamp(seconds: float) -> object:
        return time_cls(sec=int(seconds), nanosec=round((seconds % 1) * 1e9))

    def quaternion(yaw: float) -> object:
        return quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    bag = tmp_path / ("imu" if with_imu else "odom")
    cov = np.zeros(36)
    with Writer(bag, version=9) as writer:
        scans = writer.add_connection("/front/scan", scan_type, typestore=typestore)
        other = None
        if extra_scan_topic:
            other = writer.add_connection("/rear/scan", scan_type, typestore=typestore)
        odom = writer.add_connection("/odom", odom_type, typestore=typestore)
        imu = writer.add_connection("/imu", imu_type, typestore=typestore) if with_imu else None
        # odometry at 0, 1, 2 s: x = t, heading = 0.2 t; IMU heading = 0.3 t
        for second in (0.0, 1.0, 2.0):
            pose = t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=second, y=0.0, z=0.0),
                orientation=quaternion(0.2 * second),
            )
            msg = t[odom_type](
                header=header(stamp=stamp(second), frame_id="odom"),
                child_frame_id="base_link",
                pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
                twist=t["geometry_msgs/msg/TwistWithCovariance"](
                    twist=t["geometry_msgs/msg/Twist"](
                        linear=vec(x=0.0, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0)
                    ),
                    covariance=cov,
                ),
            )
            ns = round(second * 1e9)
            writer.write(odom, ns, typestore.serialize_cdr(msg, odom_type))
            if imu is not None:
                msg = t[imu_type](
                    header=header(stamp=stamp(second), frame_id="imu"),
                    orientation=quaternion(0.3 * second),
                    orientation_covariance=np.zeros(9),
                    angular_velocity=vec(x=0.0, y=0.0, z=0.0),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=vec(x=0.0, y=0.0, z=0.0),
                    linear_acceleration_covariance=np.zeros(9),
                )
                writer.write(imu, ns, typestore.serialize_cdr(msg, imu_type))
        for second in (0.5, 1.5, 2.5):
            msg = t[scan_type](
                header=header(stamp=stamp(second), frame_id="laser"),
                angle_min=-0.5,
                angle_max=0.5,
                angle_increment=0.5,
                time_increment=0.0,
                scan_time=0.0,
                range_min=0.25,
                range_max=10.0,
                ranges=np.array([1.0, np.inf, 0.1], dtype=np.float32),
                intensities=np.zeros(0, dtype=np.float32),
            )
            raw = typestore.serialize_cdr(msg, scan_type)
            writer.write(scans, round(second * 1e9), raw)
            if other is not None:
                writer.write(other, round(second * 1e9), raw)
    return bag


def test_pose_is_interpolated_from_odometry(tmp_path: Path) -> None:
    log = read_rosbag(_typestore_messages(tmp_path, with_imu=False))
    assert [s.time_s for s in log.scans] == [0.5, 1.5, 2.5]
    assert_allclose([s.pose.x_m for s in log.scans], [0.5, 1.5, 2.0])  # held after the end
    assert_allclose([s.pose.heading_rad for s in log.scans], [0.1, 0.3, 0.4])
    scan = log.scans[0]
    assert scan.valid.tolist() == [True, False, False]  # inf: no return; 0.1 < range_min
    assert log.report.max_range_readings == 3
    assert log.report.invalid_readings == 3
    assert log.report.heading_source == "odometry"


def test_heading_comes_from_the_imu_when_there_is_one(tmp_path: Path) -> None:
    bag = _typestore_messages(tmp_path, with_imu=True)
    log = read_rosbag(bag)
    assert log.report.heading_source == "imu"
    assert_allclose([s.pose.heading_rad for s in log.scans], [0.15, 0.45, 0.6])
    assert_allclose([s.pose.x_m for s in log.scans], [0.5, 1.5, 2.0])
    odometry = read_rosbag(bag, heading="odometry")
    assert odometry.report.heading_source == "odometry"
    assert_allclose([s.pose.heading_rad for s in odometry.scans], [0.1, 0.3, 0.4])


def test_topics_are_chosen_or_reported(tmp_path: Path) -> None:
    bag = _typestore_messages(tmp_path, with_imu=False, extra_scan_topic=True)
    with pytest.raises(ScanError, match="several sensor_msgs/msg/LaserScan topics"):
        read_rosbag(bag)
    assert len(read_rosbag(bag, scan_topic="/rear/scan").scans) == 3
    with pytest.raises(ScanError, match="is not sensor_msgs/msg/LaserScan"):
        read_rosbag(bag, scan_topic="/odom")
    with pytest.raises(ScanError, match="no sensor_msgs/msg/Imu topic"):
        read_rosbag(bag, scan_topic="/rear/scan", heading="imu")
    assert len(read_rosbag(bag, scan_topic="/rear/scan", max_scans=2).scans) == 2


def test_writer_refuses_what_laser_scan_cannot_hold(tmp_path: Path) -> None:
    uneven = Scan(1.0, Pose(0, 0, 0), [0.0, 0.1, 0.3], [1.0, 1.0, 1.0], [True] * 3)
    with pytest.raises(ScanError, match="evenly spaced"):
        write_rosbag(tmp_path / "a", [uneven])
    negative = Scan(-1.0, Pose(0, 0, 0), [0.0, 0.1], [1.0, 1.0], [True] * 2)
    with pytest.raises(ScanError, match="negative"):
        write_rosbag(tmp_path / "b", [negative])
    write_rosbag(tmp_path / "c", float32_exact_scans())
    with pytest.raises(ScanError, match="exists"):
        write_rosbag(tmp_path / "c", float32_exact_scans())
    with pytest.raises(ScanError, match="storage"):
        write_rosbag(tmp_path / "d", [], storage="zip")  # type: ignore[arg-type]
    with pytest.raises(ScanError, match="no such bag"):
        read_rosbag(tmp_path / "missing")


def test_convert_command_writes_a_bag_of_the_log(
    tmp_path: Path, intel_log: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    head = tmp_path / "head.log"
    with open_text(intel_log) as stream:
        head.write_text("".join(itertools.islice(stream, 300)), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["convert", str(head), "--to", "rosbag", str(out), "--storage", "mcap"]) == 0
    assert "wrote" in capsys.readouterr().out
    original = read_carmen(head)
    back = read_rosbag(out)
    assert len(back.scans) == len(original.scans) > 0
    assert back.scans[-1].pose.x_m == original.scans[-1].pose.x_m
    # a second run would overwrite: one clear line and exit code 2, no traceback
    assert main(["convert", str(head), "--to", "rosbag", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["convert", str(tmp_path / "nope.log"), "--to", "rosbag", str(out)]) == 2


def test_read_log_guesses_the_format(tmp_path: Path, intel_log: Path) -> None:
    from tbmap.io import guess_format, read_log

    write_rosbag(tmp_path / "bag", float32_exact_scans())
    assert guess_format(tmp_path / "bag") == "rosbag"
    assert guess_format(intel_log) == "carmen"
    bag = read_log(tmp_path / "bag")
    assert (bag.format, len(bag.scans)) == ("rosbag", 6)
    assert "6 scans on /scan" in bag.report
    log = read_log(intel_log, max_range_m=10.0)
    assert log.format == "carmen"
    assert len(log.scans) == 910
    with pytest.raises(ScanError, match="format"):
        read_log(intel_log, format="bag")  # type: ignore[arg-type]
    with pytest.raises(ScanError):
        read_log(intel_log, format="rosbag")  # a file that is not a bag


def test_a_bag_of_scans_alone_gives_the_origin_and_no_heading(tmp_path: Path) -> None:
    typestore = get_typestore(Stores.ROS2_HUMBLE)
    t = typestore.types
    scan_type = "sensor_msgs/msg/LaserScan"
    msg = t[scan_type](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=3, nanosec=0), frame_id="laser"
        ),
        angle_min=0.0,
        angle_max=0.5,
        angle_increment=0.5,
        time_increment=0.0,
        scan_time=0.0,
        range_min=0.1,
        range_max=5.0,
        ranges=np.array([1.0, np.nan], dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32),
    )
    with Writer(tmp_path / "bag", version=9) as writer:
        connection = writer.add_connection("/scan", scan_type, typestore=typestore)
        writer.write(connection, 3_000_000_000, typestore.serialize_cdr(msg, scan_type))
    log = read_rosbag(tmp_path / "bag")
    (scan,) = log.scans
    assert (scan.pose.x_m, scan.pose.y_m, scan.pose.heading_rad) == (0.0, 0.0, 0.0)
    assert log.report.heading_source == "none"
    assert scan.valid.tolist() == [True, False]  # NaN: an invalid reading
    assert log.report.invalid_readings == 1
    with pytest.raises(ScanError, match="no nav_msgs/msg/Odometry topic"):
        read_rosbag(tmp_path / "bag", heading="odometry")
