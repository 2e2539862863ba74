# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Road profiles of the field-test simulator: built in or from a CSV file.

Built-in profiles rebuild the paper's two G4218 test sections (Table 1) with seeded, realistic
local grade variation, plus a short steep descent. Table 1 is not self-consistent: section 1 is
listed at -2.06 % average over 18.23 km with a 436.983 m height difference, which is -2.397 %;
section 2 at -2.40 % over 18.97 km with 384.01 m, which is -2.024 %. The average-slope column
looks swapped between the rows. The lengths agree with the pile numbers (ZK81+930 to ZK63+700 is
exactly 18.230 km; ZK52+510 to ZK33+545 is 18.965 km, printed rounded as 18.97 km) and the
height differences are given to the millimetre, so the profiles keep **length and height
difference** and their mean grades follow from them (-2.397 %, -2.025 %).

The profile type itself, :class:`~brake_monitor.physics.road_profile.RoadProfile`, lives in
:mod:`brake_monitor.physics.road_profile` (shared with the energy ledger and GSRS).

Grade is signed rise over run (dz/dx): a descent is negative (docs/architecture.md).
"""

from collections.abc import Sequence
import csv
from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Optional
import zlib

from brake_monitor.errors import InputError
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.sources.road_files import MAX_ABS_GRADE, read_road_csv, StrPath
import numpy as np
from numpy.typing import NDArray

#: Paper Table 1, section 1: ZK81+930 to ZK63+700 (m).
SECTION1_LENGTH_M = 81930.0 - 63700.0
#: Paper Table 1, section 1: relative height difference (m).
SECTION1_DROP_M = 436.983
#: Paper Table 1, section 2: ZK52+510 to ZK33+545 (m; the table prints 18.97 km).
SECTION2_LENGTH_M = 52510.0 - 33545.0
#: Paper Table 1, section 2: relative height difference (m).
SECTION2_DROP_M = 384.01
#: Paper Table 1: the average slopes as printed (%), kept for reference and documentation.
TABLE1_AVERAGE_SLOPE_PERCENT = (-2.06, -2.40)
#: Paper Table 1: spacing between the two continuous downhill sections (km).
TABLE1_SECTION_SPACING_M = 11148.0


def _segment_lengths(rng: np.random.Generator, total_m: float, lo_m: float,
                     hi_m: float) -> NDArray[np.float64]:
    """Return segment lengths in ``[lo_m, hi_m]`` summing to ``total_m``."""
    lengths = []
    remaining = total_m
    while remaining > hi_m:
        n = float(rng.uniform(lo_m, hi_m))
        lengths.append(n)
        remaining -= n
    if lengths and remaining < lo_m / 2:
        lengths[-1] += remaining
    else:
        lengths.append(remaining)
    return np.array(lengths)


@dataclass(frozen=True)
class Block:
    """One stretch of a synthetic profile: length, exact drop, grade spread, segment lengths."""

    name: str
    length_m: float
    drop_m: float
    grade_spread: float
    segment_m: tuple[float, float] = (300.0, 1200.0)


def _block_grades(block: Block, seed: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (segment lengths, grades) of one block: mean +- spread, exact drop."""
    rng = np.random.default_rng([int(seed), zlib.crc32(block.name.encode())])
    lengths = _segment_lengths(rng, block.length_m, *block.segment_m)
    mean = -block.drop_m / block.length_m
    spread = block.grade_spread
    dev = rng.uniform(-spread, spread, len(lengths))
    for _ in range(100):  # re-centre, keep inside the band; converges in a few passes
        dev -= np.dot(dev, lengths) / block.length_m
        if np.all(np.abs(dev) <= spread):
            break
        dev = np.clip(dev, -spread, spread)
    grades = mean + dev
    grades += (mean * block.length_m - np.dot(grades, lengths)) / block.length_m  # exact drop
    return lengths, grades


def synthetic_profile(name: str, blocks: Sequence[Block], start_elevation_m: float, seed: int,
                      k_value_m: float = 6000.0, step_m: float = 10.0,
                      **info: Any) -> RoadProfile:
    """
    Return a seeded profile made of ``blocks`` (:class:`Block`), each losing exactly its drop.

    Each block has piecewise constant design grades ``mean +- grade_spread`` (uniform,
    re-centred so its height difference is exact) on segments of ``segment_m`` length; all
    segments are joined by parabolic vertical curves of length ``k_value_m * |grade change|``
    (the K value of JTG D20; at most 40 % of either adjacent segment). The curves are
    symmetric about their intersection points, so they leave every block's drop unchanged.
    Sampled every ``step_m``. A block's grades depend only on the seed and its name.
    """
    parts = [_block_grades(b, seed) for b in blocks]
    lengths = np.concatenate([p[0] for p in parts])
    grades = np.concatenate([p[1] for p in parts])
    length_m = float(sum(b.length_m for b in blocks))
    pvi_x = np.concatenate(([0.0], np.cumsum(lengths)))
    pvi_z = start_elevation_m + np.concatenate(([0.0], np.cumsum(grades * lengths)))
    # Block ends exactly where the blocks say (no rounding drift).
    ends_x = np.cumsum([b.length_m for b in blocks])
    ends_z = start_elevation_m - np.cumsum([b.drop_m for b in blocks])
    ends_i = np.cumsum([len(p[0]) for p in parts])
    pvi_x[ends_i], pvi_z[ends_i] = ends_x, ends_z
    n = int(math.ceil(length_m / step_m))
    x = np.unique(np.concatenate((np.linspace(0.0, length_m, n + 1), ends_x)))
    z = np.interp(x, pvi_x, pvi_z)
    for k in range(1, len(lengths)):
        dg = grades[k] - grades[k - 1]
        half = min(k_value_m * abs(dg), 0.8 * lengths[k - 1], 0.8 * lengths[k]) / 2.0
        if half <= 0.0:
            continue
        a, b = pvi_x[k] - half, pvi_x[k] + half
        inside = (x > a) & (x < b)
        u = x[inside] - a
        z[inside] = pvi_z[k] - grades[k - 1] * (pvi_x[k] - x[inside]) + dg * u * u / (4 * half)
    segments = tuple((float(pvi_x[i]), float(pvi_x[i + 1]), float(grades[i]))
                     for i in range(len(lengths)))
    return RoadProfile(name, x, z, source=f'built-in (seed {seed})', segments=segments, **info)


#: Paper Table 1 blocks (chosen spreads: +-2 % around the mean on the test sections; the
#: stretch between them, 11.148 km of gentler road, +-1.5 % around -1.1 %).
SECTION1 = Block('g4218_section1', SECTION1_LENGTH_M, SECTION1_DROP_M, 0.02)
SECTION2 = Block('g4218_section2', SECTION2_LENGTH_M, SECTION2_DROP_M, 0.02)
SECTION1_START_ELEVATION_M = 1480.0  # chosen; G4218 climbs ~1,800 m from Ya'an to Kangding
SECTION2_START_ELEVATION_M = 920.0   # chosen
CONNECTOR = Block('g4218_between', TABLE1_SECTION_SPACING_M,
                  SECTION1_START_ELEVATION_M - SECTION1_DROP_M - SECTION2_START_ELEVATION_M,
                  0.015)


_TOWARD_YAAN = {'start_lat_deg': 29.96, 'start_lon_deg': 102.33, 'start_bearing_deg': 95.0}

#: Built-in profiles: name -> (blocks, start elevation, synthetic_profile keywords). Map
#: positions are chosen near the G4218 Ya'an-Kangding line.
BUILTIN_PROFILES: dict[str, tuple[tuple[Block, ...], float, dict[str, Any]]] = {
    'g4218_section1': ((SECTION1,), SECTION1_START_ELEVATION_M, {
        'description': "G4218 Ya'an-Kangding, test section 1 (paper Table 1): ZK81+930 to "
                       'ZK63+700, 18.230 km, 436.983 m drop (mean -2.397 %)',
        **_TOWARD_YAAN}),
    'g4218_section2': ((SECTION2,), SECTION2_START_ELEVATION_M, {
        'description': "G4218 Ya'an-Kangding, test section 2 (paper Table 1): ZK52+510 to "
                       'ZK33+545, 18.965 km, 384.01 m drop (mean -2.025 %)',
        'start_lat_deg': 29.99, 'start_lon_deg': 102.65, 'start_bearing_deg': 80.0}),
    'g4218': ((SECTION1, CONNECTOR, SECTION2), SECTION1_START_ELEVATION_M, {
        'description': "G4218 Ya'an-Kangding, both test sections of paper Table 1 and the "
                       '11.148 km between them: 48.343 km, 944 m drop',
        **_TOWARD_YAAN}),
    'steep_short': ((Block('steep_short', 4000.0, 280.0, 0.01, (400.0, 900.0)),), 850.0, {
        'description': 'Short steep descent: 4.0 km at 6-8 % (mean -7.0 %, 280 m drop)',
        'k_value_m': 3000.0, 'default_speed_kmh': 40.0,
        'start_lat_deg': 30.05, 'start_lon_deg': 102.9, 'start_bearing_deg': 120.0}),
}


def builtin_profile(name: str, seed: int = 1) -> RoadProfile:
    """Return built-in profile ``name`` drawn with ``seed`` (InputError for an unknown name)."""
    try:
        blocks, start, options = BUILTIN_PROFILES[name]
    except KeyError:
        raise InputError(f"unknown profile '{name}' (built-in: "
                         f"{', '.join(BUILTIN_PROFILES)}; or give a CSV file)") from None
    return synthetic_profile(name, blocks, start, seed, **options)


def load_profile_csv(path: StrPath, name: Optional[str] = None,
                     max_abs_grade: float = MAX_ABS_GRADE) -> RoadProfile:
    """
    Read a profile CSV with columns ``chainage_m`` and ``elevation_m`` (others not used).

    The file is read by :func:`brake_monitor.sources.road_files.read_road_csv`, the one road
    CSV reader (its checks: strictly increasing chainage, no interval steeper than
    ``max_abs_grade``, elevations on earth, lat/lon when given); any problem raises InputError
    naming file and line. The simulator uses chainage and elevation only.
    """
    road = read_road_csv(path, max_abs_grade)
    return RoadProfile(name or road.name, road.chainage_m, road.elevation_m, source=road.source,
                       description=f'profile from {Path(path).name}')


def write_profile_csv(profile: RoadProfile, path: StrPath) -> None:
    """Write ``profile`` as a CSV with columns chainage_m, elevation_m."""
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['chainage_m', 'elevation_m'])
        for x, z in zip(profile.chainage_m, profile.elevation_m):
            w.writerow([f'{x:.3f}', f'{z:.4f}'])


def get_profile(name_or_path: StrPath, seed: int = 1) -> RoadProfile:
    """Return the built-in profile of that name, or the profile read from that CSV file."""
    text = str(name_or_path)
    if text in BUILTIN_PROFILES:
        return builtin_profile(text, seed)
    path = Path(text)
    if path.suffix.lower() == '.csv' or path.exists():
        return load_profile_csv(path)
    return builtin_profile(text, seed)


def surveyed_elevation_m(chainage_m: NDArray[np.float64], grades: NDArray[np.float64],
                         start_elevation_m: float, grade_std: float, correlation_m: float,
                         seed: int) -> NDArray[np.float64]:
    """
    Return the elevations a survey of a road gives: its grades off by a Gauss-Markov error.

    The error has std ``grade_std`` and is correlated over ``correlation_m`` of chainage
    (exact discretisation over each interval), drawn from ``default_rng([seed, 99])``; the
    elevation is integrated from ``start_elevation_m`` over ``chainage_m``'s intervals.
    """
    dx = np.diff(chainage_m)
    rng = np.random.default_rng([seed, 99])
    a = np.exp(-dx / correlation_m)
    err = np.zeros(len(dx))
    e = grade_std * rng.standard_normal()
    for k in range(len(dx)):
        e = a[k] * e + grade_std * math.sqrt(1.0 - a[k] ** 2) * rng.standard_normal()
        err[k] = e
    return start_elevation_m + np.concatenate(([0.0], np.cumsum((grades + err) * dx)))
