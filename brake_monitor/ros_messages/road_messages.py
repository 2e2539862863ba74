# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The road profile topic and the look-ahead topics of the advisor, as standard messages.

- ``road/profile`` (subscribed; publish it latched: reliable, transient local, depth 1):
  **nav_msgs/Path**, the standard stamped polyline (common_interfaces has no geographic path;
  geographic_msgs/GeoPath is not in it). Its ``header.frame_id`` says what the poses hold:

  - ``wgs84``: ``position.x`` = longitude (deg), ``position.y`` = latitude (deg),
    ``position.z`` = elevation (m), one pose per track point in driving order; the chainage is
    the haversine distance along them, as for a GPX track;
  - ``road_profile``: ``position.x`` = chainage (m, horizontal, increasing),
    ``position.z`` = elevation (m), ``y`` unused; no positions, so the truck is matched by
    odometry from the profile's start.

  Orientation is unused (identity). A path with any other frame, fewer than two poses, a
  chainage that does not increase or a grade beyond ``road.max_abs_grade`` is refused with one
  line naming the problem.
- ``advice/distance_to_bottom``, ``advice/distance_to_warning``, ``advice/distance_to_fade``:
  sensor_msgs/Range as ``advice/safe_distance`` (REP 117: +Inf = not before the end of the
  profile, NaN = not known: no profile match yet); ``max_range`` the advisor's
  ``max_distance_m``.
- ``advice/bottom_temperature_predicted/<group>``: sensor_msgs/Temperature, the drum temperature
  predicted at the bottom of the descent (degC, variance 0 = unknown).

All stamped with the estimate's time. Published only while a profile is loaded.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Optional, TYPE_CHECKING

from brake_monitor.errors import InputError
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.ros_messages.conversions import to_stamp
from brake_monitor.ros_messages.estimate_messages import range_msg
from brake_monitor.sources.road_files import horizontal_distances_m
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
from sensor_msgs.msg import Range, Temperature

if TYPE_CHECKING:  # annotations only
    from brake_monitor.advice.lookahead import RoadAhead

PROFILE_TOPIC = 'road/profile'
WGS84_FRAME = 'wgs84'
CHAINAGE_FRAME = 'road_profile'
BOTTOM_TOPIC = 'advice/distance_to_bottom'
WARNING_TOPIC = 'advice/distance_to_warning'
FADE_TOPIC = 'advice/distance_to_fade'
BOTTOM_TEMPERATURE_TOPIC = 'advice/bottom_temperature_predicted/'


def profile_from_path(msg: Any, max_abs_grade: float = 0.30,
                      name: str = PROFILE_TOPIC) -> RoadProfile:
    """Return the RoadProfile of a nav_msgs/Path (see the module docstring; InputError)."""
    frame = msg.header.frame_id
    poses = msg.poses
    if frame not in (WGS84_FRAME, CHAINAGE_FRAME):
        raise InputError(f'{name}: frame_id {frame!r} is neither {WGS84_FRAME!r} (x lon, y lat '
                         f'deg, z elevation m) nor {CHAINAGE_FRAME!r} (x chainage m, z elevation)')
    if len(poses) < 2:
        raise InputError(f'{name}: a road profile needs at least two poses, got {len(poses)}')
    xyz = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in poses])
    if not np.isfinite(xyz).all():
        raise InputError(f'{name}: pose {int(np.argmin(np.isfinite(xyz).all(axis=1)))} is not '
                         'finite')
    z = xyz[:, 2]
    lat = lon = None
    if frame == WGS84_FRAME:
        lon, lat = xyz[:, 0], xyz[:, 1]
        if np.any(np.abs(lat) > 90.0) or np.any(np.abs(lon) > 180.0):
            raise InputError(f'{name}: a position is not a latitude/longitude in degrees')
        step = horizontal_distances_m(lat, lon)
        keep = np.concatenate(([True], step[1:] >= 0.01))
        x = np.cumsum(step)[keep]
        z, lat, lon = z[keep], lat[keep], lon[keep]
    else:
        x = xyz[:, 0]
    if len(x) < 2 or np.any(np.diff(x) <= 0.0):
        raise InputError(f'{name}: the chainage does not increase along the poses')
    grades = np.diff(z) / np.diff(x)
    if np.any(np.abs(grades) > max_abs_grade):
        k = int(np.argmax(np.abs(grades)))
        raise InputError(f'{name}: grade {grades[k] * 100:.1f} % between poses {k} and {k + 1} '
                         f'is steeper than +-{max_abs_grade * 100:.0f} %')
    info: dict[str, Any] = {}
    if lat is not None and lon is not None:
        info = {'lat_deg': lat, 'lon_deg': lon, 'start_lat_deg': float(lat[0]),
                'start_lon_deg': float(lon[0])}
    return RoadProfile(name, x - x[0], z, source=f'topic {name} ({frame})', **info)


def path_from_profile(profile: RoadProfile, stamp_s: float = 0.0) -> Path:
    """Return ``profile`` as a nav_msgs/Path: frame wgs84 with positions, else road_profile."""
    msg = Path()
    msg.header.stamp = to_stamp(stamp_s)
    geo = profile.lat_deg is not None and profile.lon_deg is not None
    msg.header.frame_id = WGS84_FRAME if geo else CHAINAGE_FRAME
    lat = profile.lat_deg if profile.lat_deg is not None else profile.distances_m
    lon = profile.lon_deg if profile.lon_deg is not None else profile.distances_m
    for k, (x, z) in enumerate(zip(profile.distances_m, profile.elevation_m)):
        pose = PoseStamped()
        pose.header = msg.header
        if geo:
            pose.pose.position.x = float(lon[k])
            pose.pose.position.y = float(lat[k])
        else:
            pose.pose.position.x = float(x)
        pose.pose.position.z = float(z)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def road_ahead_topics(group_names: Iterable[str]) -> dict[str, type]:
    """Return ``{topic: msg_type}`` of the look-ahead for ``group_names``."""
    out: dict[str, type] = {BOTTOM_TOPIC: Range, WARNING_TOPIC: Range, FADE_TOPIC: Range}
    out.update({BOTTOM_TEMPERATURE_TOPIC + g: Temperature for g in group_names})
    return out


def road_ahead_messages(ahead: 'RoadAhead', group_names: Iterable[str],
                        frame_id: str = 'base_link',
                        max_distance_m: float = 1.0e5,
                        timestamp: Optional[float] = None) -> list[tuple[str, Any]]:
    """Return ``[(topic, msg)]`` of one RoadAhead, stamped ``timestamp`` (its own if None)."""
    stamp = to_stamp(ahead.timestamp if timestamp is None else timestamp)

    def limited(d: float) -> float:
        return math.inf if math.isfinite(d) and d > max_distance_m else d
    out: list[tuple[str, Any]] = [
        (BOTTOM_TOPIC, range_msg(stamp, frame_id, ahead.distance_to_bottom_m, max_distance_m)),
        (WARNING_TOPIC, range_msg(stamp, frame_id, limited(ahead.distance_to_warning_m),
                                  max_distance_m)),
        (FADE_TOPIC, range_msg(stamp, frame_id, limited(ahead.distance_to_fade_m),
                               max_distance_m))]
    for g, t in zip(group_names, ahead.bottom_temperature_c):
        msg = Temperature()
        msg.header.stamp = stamp
        msg.header.frame_id = frame_id
        msg.temperature = float(t)
        msg.variance = 0.0
        out.append((BOTTOM_TEMPERATURE_TOPIC + g, msg))
    return out
