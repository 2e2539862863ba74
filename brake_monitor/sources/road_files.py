# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Road profile files: CSV (chainage, elevation, optional lat/lon/section) and GPX tracks.

Read into plain arrays (:class:`RoadFile`); ``estimation.road_match.load_road_profile`` turns
them into the package's :class:`~brake_monitor.physics.road_profile.RoadProfile` (sources and
physics are peers, so this module does not import physics). :func:`read_road_csv` is the one
road CSV reader: the simulator's ``--profile`` file (``sim.profiles.load_profile_csv``) is read
by it too.

- **CSV**: a header with ``chainage_m`` and ``elevation_m`` (required), ``lat`` and ``lon``
  (degrees WGS 84, optional, both or neither; ``latitude_deg`` / ``longitude_deg`` accepted)
  and ``section`` (optional, the name of the grade section a point starts). ``#`` lines are
  comments. Chainage must increase strictly.
- **GPX 1.0/1.1**: every ``<trkpt lat lon>`` with an ``<ele>``, in file order; each ``<trk>``
  is one grade section named by its ``<name>``. Chainage is the horizontal distance along the
  points (local tangent plane of each pair, haversine-accurate below 1 mm per km at these
  spacings); consecutive points less than 0.01 m apart are one point. The GPX is parsed with
  the standard library's expat, which gives the line of every element: a bad file is named
  with file, line and problem, which gpxpy cannot do (it reports no line for a missing
  ``<ele>``), and no dependency is needed.

Every problem is one :class:`~brake_monitor.errors.InputError` naming file, line and problem.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import math
import os
from pathlib import Path
from typing import Optional, Union
from xml.parsers import expat

from brake_monitor.errors import InputError
import numpy as np
from numpy.typing import NDArray

StrPath = Union[str, 'os.PathLike[str]']

#: Largest |grade| a profile file may have (the schema's ``road.max_abs_grade`` upper bound).
MAX_ABS_GRADE = 0.30
#: Mean earth radius (m, IUGG), for the local tangent plane.
EARTH_RADIUS_M = 6371008.8
#: GPX points closer than this (m) are one point.
DUPLICATE_M = 0.01
_LAT_NAMES = ('lat', 'latitude_deg')
_LON_NAMES = ('lon', 'longitude_deg')


@dataclass(frozen=True)
class RoadFile:
    """
    A road profile as read from a file: points in order, SI (m) and degrees WGS 84.

    ``sections`` lists ``(start chainage m, name)`` of the named grade sections (may be empty).
    """

    name: str
    source: str
    chainage_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    lat_deg: Optional[NDArray[np.float64]] = None
    lon_deg: Optional[NDArray[np.float64]] = None
    sections: tuple[tuple[float, str], ...] = ()
    description: str = ''


def read_road_file(path: StrPath, max_abs_grade: float = MAX_ABS_GRADE) -> RoadFile:
    """Return the RoadFile of a ``.csv`` or ``.gpx`` file (by suffix; InputError otherwise)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == '.gpx':
        return read_road_gpx(p, max_abs_grade)
    if suffix in ('.csv', '.txt'):
        return read_road_csv(p, max_abs_grade)
    raise InputError(f'{p}: not a road profile file (want .csv or .gpx)')


def _read_text(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f'{path}: cannot read road profile: {err.strerror}') from None
    if b'\x00' in data:
        raise InputError(f'{path}: not a text file')
    try:
        return data.decode('utf-8-sig')
    except UnicodeDecodeError:
        raise InputError(f'{path}: not a UTF-8 text file') from None


def _number(text: str, path: Path, lineno: int, column: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise InputError(f'{path}: line {lineno}: {column} {text!r} is not a number') from None
    if not math.isfinite(value):
        raise InputError(f'{path}: line {lineno}: {column} {text!r} is not finite')
    return value


def _check_point(path: Path, lineno: int, x: float, z: float, xs: list[float],
                 zs: list[float], max_abs_grade: float) -> None:
    """Refuse (InputError) a chainage not increasing, a grade too steep, a bad elevation."""
    if not -500.0 <= z <= 9000.0:
        raise InputError(f'{path}: line {lineno}: elevation {z:g} m is not an elevation on '
                         'earth')
    if not xs:
        return
    if x <= xs[-1]:
        raise InputError(f'{path}: line {lineno}: chainage {x:g} m does not increase '
                         f'(previous {xs[-1]:g})')
    if abs(z - zs[-1]) > max_abs_grade * (x - xs[-1]):
        grade = (z - zs[-1]) / (x - xs[-1])
        raise InputError(f'{path}: line {lineno}: grade {grade * 100:.1f} % from the previous '
                         f'point is steeper than +-{max_abs_grade * 100:.0f} %')


def _check_position(path: Path, lineno: int, lat: float, lon: float) -> None:
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise InputError(f'{path}: line {lineno}: position ({lat:g}, {lon:g}) is not a '
                         'latitude/longitude in degrees')


def _column(columns: list[str], names: tuple[str, ...]) -> Optional[int]:
    for name in names:
        if name in columns:
            return columns.index(name)
    return None


def read_road_csv(path: StrPath, max_abs_grade: float = MAX_ABS_GRADE) -> RoadFile:
    """Return the RoadFile of a profile CSV (see the module docstring for its columns)."""
    path = Path(path)
    text = _read_text(path)
    rows = [(i + 1, line) for i, line in enumerate(text.splitlines())
            if line.strip() and not line.lstrip().startswith('#')]
    if not rows:
        raise InputError(f'{path}: empty road profile (want columns chainage_m, elevation_m)')
    head_no, head = rows[0]
    columns = [c.strip() for c in next(csv.reader([head]))]
    for want in ('chainage_m', 'elevation_m'):
        if want not in columns:
            raise InputError(f'{path}: line {head_no}: header has no column {want!r} '
                             f'(found: {", ".join(columns)[:200]!r})')
    ci, ei = columns.index('chainage_m'), columns.index('elevation_m')
    lat_i, lon_i = _column(columns, _LAT_NAMES), _column(columns, _LON_NAMES)
    if (lat_i is None) != (lon_i is None):
        raise InputError(f'{path}: line {head_no}: give both lat and lon columns or neither')
    si = _column(columns, ('section',))
    xs: list[float] = []
    zs: list[float] = []
    lats: list[float] = []
    lons: list[float] = []
    sections: list[tuple[float, str]] = []
    for lineno, line in rows[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        need = max(i for i in (ci, ei, lat_i, lon_i) if i is not None)
        if len(cells) <= need:
            raise InputError(f'{path}: line {lineno}: {len(cells)} columns, header has '
                             f'{len(columns)}')
        x = _number(cells[ci], path, lineno, 'chainage_m')
        z = _number(cells[ei], path, lineno, 'elevation_m')
        _check_point(path, lineno, x, z, xs, zs, max_abs_grade)
        if lat_i is not None and lon_i is not None:
            lat = _number(cells[lat_i], path, lineno, columns[lat_i])
            lon = _number(cells[lon_i], path, lineno, columns[lon_i])
            _check_position(path, lineno, lat, lon)
            lats.append(lat)
            lons.append(lon)
        if si is not None and si < len(cells) and cells[si] and \
                (not sections or sections[-1][1] != cells[si]):
            sections.append((x, cells[si]))
        xs.append(x)
        zs.append(z)
    if len(xs) < 2:
        raise InputError(f'{path}: a road profile needs at least two points, found {len(xs)}')
    return RoadFile(path.stem, str(path), np.array(xs), np.array(zs),
                    np.array(lats) if lat_i is not None else None,
                    np.array(lons) if lon_i is not None else None, tuple(sections),
                    f'road profile from {path.name}')


def horizontal_distances_m(lat_deg: NDArray[np.float64],
                           lon_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the distance of each point from the previous one (m; haversine, first 0)."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    dlat, dlon = np.diff(lat), np.diff(lon)
    a = np.sin(dlat / 2) ** 2 + np.cos(lat[:-1]) * np.cos(lat[1:]) * np.sin(dlon / 2) ** 2
    return np.concatenate(([0.0], 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.minimum(a, 1.0)))))


class _GpxHandler:
    """Expat callbacks collecting track points (lat, lon, ele, line) and track names."""

    def __init__(self, path: Path, parser: expat.XMLParserType) -> None:
        self.path, self.parser = path, parser
        self.points: list[tuple[float, float, Optional[float], int]] = []
        self.tracks: list[tuple[int, str]] = []  # (index of first point, name)
        self.stack: list[str] = []
        self.text: list[str] = []
        self.point: Optional[list] = None

    def start(self, tag: str, attrs: dict[str, str]) -> None:
        local = tag.rsplit(':', 1)[-1].rsplit(' ', 1)[-1]
        self.stack.append(local)
        self.text = []
        line = self.parser.CurrentLineNumber
        if local == 'trk':
            self.tracks.append((len(self.points), ''))
        elif local == 'trkpt':
            for key in ('lat', 'lon'):
                if key not in attrs:
                    raise InputError(f'{self.path}: line {line}: trkpt has no {key} attribute')
            lat = _number(attrs['lat'], self.path, line, 'lat')
            lon = _number(attrs['lon'], self.path, line, 'lon')
            _check_position(self.path, line, lat, lon)
            self.point = [lat, lon, None, line]

    def end(self, tag: str) -> None:
        local = self.stack.pop() if self.stack else tag
        line = self.parser.CurrentLineNumber
        if local == 'ele' and self.point is not None:
            self.point[2] = _number(''.join(self.text).strip(), self.path, line, 'ele')
        elif local == 'name' and self.stack and self.stack[-1] == 'trk' and self.tracks:
            start, _ = self.tracks[-1]
            self.tracks[-1] = (start, ''.join(self.text).strip())
        elif local == 'trkpt' and self.point is not None:
            lat, lon, ele, first = self.point
            if ele is None:
                raise InputError(f'{self.path}: line {first}: trkpt has no <ele> (a road '
                                 'profile needs elevations)')
            self.points.append((lat, lon, ele, first))
            self.point = None

    def chars(self, data: str) -> None:
        self.text.append(data)


def read_road_gpx(path: StrPath, max_abs_grade: float = MAX_ABS_GRADE) -> RoadFile:
    """Return the RoadFile of a GPX track with elevations (see the module docstring)."""
    path = Path(path)
    text = _read_text(path)
    parser = expat.ParserCreate(namespace_separator=' ')
    handler = _GpxHandler(path, parser)
    parser.StartElementHandler = handler.start
    parser.EndElementHandler = handler.end
    parser.CharacterDataHandler = handler.chars
    # no DTDs or external entities: a GPX needs none (and so no entity expansion)
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.EntityDeclHandler = _refuse_entities(path, parser)
    try:
        parser.Parse(text, True)
    except expat.ExpatError as err:
        raise InputError(f'{path}: line {err.lineno}: not valid XML: '
                         f'{expat.ErrorString(err.code)}') from None
    pts = handler.points
    if len(pts) < 2:
        raise InputError(f'{path}: a road profile needs at least two track points with '
                         f'<ele>, found {len(pts)}')
    lat = np.array([p[0] for p in pts])
    lon = np.array([p[1] for p in pts])
    step = horizontal_distances_m(lat, lon)
    keep = np.concatenate(([True], step[1:] >= DUPLICATE_M))
    x = np.cumsum(step)
    xs: list[float] = []
    zs: list[float] = []
    for k in np.nonzero(keep)[0]:
        z = pts[k][2]
        assert z is not None  # end() refuses a point without <ele>
        _check_point(path, pts[k][3], float(x[k]), z, xs, zs, max_abs_grade)
        xs.append(float(x[k]))
        zs.append(z)
    if len(xs) < 2:
        raise InputError(f'{path}: all track points are at one place')
    sections = tuple((float(x[min(i, len(x) - 1)]), name or f'track {n + 1}')
                     for n, (i, name) in enumerate(handler.tracks) if i < len(pts))
    return RoadFile(path.stem, str(path), np.array(xs), np.array(zs), lat[keep], lon[keep],
                    sections if len(sections) > 1 or any(n for _, n in handler.tracks) else (),
                    f'GPX track from {path.name}')


def _refuse_entities(path: Path, parser: expat.XMLParserType):  # type: ignore[no-untyped-def]
    def refuse(name: str, *_: object) -> None:
        raise InputError(f'{path}: line {parser.CurrentLineNumber}: entity declaration '
                         f'{name!r} refused (a GPX file needs none)')
    return refuse


def write_road_csv(path: StrPath, road: RoadFile, header: str = '') -> None:
    """Write ``road`` as a profile CSV (``#`` comment lines from ``header`` first)."""
    names = dict(road.sections)
    with open(path, 'w', newline='') as f:
        for line in header.splitlines():
            f.write(f'# {line}\n')
        w = csv.writer(f)
        positions = road.lat_deg is not None and road.lon_deg is not None
        w.writerow(['chainage_m', 'elevation_m'] + (['lat', 'lon'] if positions else [])
                   + ['section'])
        for k, (x, z) in enumerate(zip(road.chainage_m, road.elevation_m)):
            row = [f'{x:.3f}', f'{z:.3f}']
            if positions:
                row += [f'{road.lat_deg[k]:.7f}', f'{road.lon_deg[k]:.7f}']  # type: ignore
            w.writerow(row + [names.get(float(x), '')])


def write_road_gpx(path: StrPath, road: RoadFile, description: str = '') -> None:
    """Write ``road`` (with positions) as a GPX 1.1 track, one ``<trk>`` per section."""
    from xml.sax.saxutils import escape
    if road.lat_deg is None or road.lon_deg is None:
        raise InputError(f'{road.name}: a GPX track needs positions')
    starts = [x for x, _ in road.sections] or [float(road.chainage_m[0])]
    names = [n for _, n in road.sections] or [road.name]
    bounds = list(np.searchsorted(road.chainage_m, starts)) + [len(road.chainage_m)]
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           '<gpx version="1.1" creator="brake_monitor" '
           'xmlns="http://www.topografix.com/GPX/1/1">',
           f'  <metadata><name>{escape(road.name)}</name>'
           f'<desc>{escape(description)}</desc></metadata>']
    for n, name in enumerate(names):
        out.append(f'  <trk><name>{escape(name)}</name><trkseg>')
        for k in range(bounds[n], bounds[n + 1]):
            out.append(f'    <trkpt lat="{road.lat_deg[k]:.7f}" lon="{road.lon_deg[k]:.7f}">'
                       f'<ele>{road.elevation_m[k]:.3f}</ele></trkpt>')
        out.append('  </trkseg></trk>')
    out.append('</gpx>')
    Path(path).write_text('\n'.join(out) + '\n')
