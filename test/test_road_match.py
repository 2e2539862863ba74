# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Map matching (estimation/road_match.py) with simulated GNSS: noise, outages, odometry error.

The GNSS here is simulated (no receiver can exist in a test): positions on the road's own
alignment plus Gauss-Markov noise, fixes missing in a tunnel, and an odometer reading 1.5 %
high, as the field-test logger of sim/writer.py makes them.
"""

import math

from brake_monitor.estimation.road_match import local_xy_m, MatchSettings, RoadMatcher
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.sources.road_files import EARTH_RADIUS_M
import numpy as np
import pytest

SETTINGS = MatchSettings(gnss_sigma_m=5.0, odometry_error_fraction=0.02, max_offset_m=50.0,
                         search_m=200.0)
LAT0, LON0 = 30.0, 102.0


def _to_latlon(east, north):
    lat = LAT0 + np.degrees(north / EARTH_RADIUS_M)
    lon = LON0 + np.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(LAT0))))
    return lat, lon


def _road(x, east, north, grade=-0.03):
    lat, lon = _to_latlon(east, north)
    return RoadProfile('test', x, 1000.0 + grade * x, source='test', lat_deg=lat, lon_deg=lon)


def curvy_road(length_m=8000.0, step_m=10.0):
    """Return a winding road (heading a sum of sines); chainage = arc length."""
    x = np.arange(0.0, length_m + step_m, step_m)
    heading = 0.6 * np.sin(x / 1500.0) + 0.3 * np.sin(x / 430.0)
    east = np.concatenate(([0.0], np.cumsum(np.sin(heading[:-1]) * step_m)))
    north = np.concatenate(([0.0], np.cumsum(np.cos(heading[:-1]) * step_m)))
    return _road(x, east, north)


def hairpin_road(leg_m=2000.0, gap_m=30.0, step_m=5.0):
    """East for ``leg_m``, a half circle of radius gap/2, back west ``gap_m`` further north."""
    r = gap_m / 2.0
    out = np.arange(0.0, leg_m, step_m)
    turn = np.linspace(0.0, math.pi, 20)
    back = np.arange(0.0, leg_m + step_m, step_m)
    east = np.concatenate((out, leg_m + r * np.sin(turn), leg_m - back))
    north = np.concatenate((0 * out, r - r * np.cos(turn), gap_m + 0 * back))
    x = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(east), np.diff(north)))))
    keep = np.concatenate(([True], np.diff(x) > 1e-6))
    return _road(x[keep], east[keep], north[keep], grade=-0.01)


def _gauss_markov(rng, n, sigma, tau, dt):
    phi = math.exp(-dt / tau)
    e = np.zeros(n)
    for k in range(1, n):
        e[k] = phi * e[k - 1] + sigma * math.sqrt(1 - phi * phi) * rng.standard_normal()
    return e


def drive(profile, speed=16.0, dt=0.1, odometer_gain=1.015, outage=(3000.0, 4200.0), seed=3,
          sigma=3.0):
    """Drive the whole road; return (true chainage, matched chainage, matcher) per step."""
    rng = np.random.default_rng(seed)
    m = RoadMatcher(profile, SETTINGS)
    e_xy = local_xy_m(profile.lat_deg, profile.lon_deg, LAT0, LON0)
    n = int(profile.length_m / speed / dt) - 1
    noise_e = _gauss_markov(rng, n, sigma, 30.0, dt)
    noise_n = _gauss_markov(rng, n, sigma, 30.0, dt)
    truth, matched = [], []
    for k in range(n):
        x = k * dt * speed
        along = x * math.hypot(1.0, float(profile.grade_at(x)))  # odometer: along the surface
        m.odometry(along * odometer_gain)
        if k % 10 == 0 and not outage[0] <= x <= outage[1]:
            east = np.interp(x, profile.distances_m, e_xy[0]) + noise_e[k]
            north = np.interp(x, profile.distances_m, e_xy[1]) + noise_n[k]
            lat, lon = _to_latlon(east, north)
            m.fix(float(lat), float(lon))
        truth.append(x)
        matched.append(m.chainage_m)
    return np.array(truth), np.array(matched), m


def test_gnss_with_noise_and_an_outage():
    profile = curvy_road()
    truth, matched, m = drive(profile)
    err = matched - truth
    fixed = ~((truth >= 3000.0) & (truth <= 4200.0))
    assert np.isfinite(err).all()
    assert np.sqrt(np.mean(err[fixed][50:] ** 2)) < 4.0   # GNSS noise 3 m, Gauss-Markov
    # through 1.2 km without fixes the learnt scale error (1.5 % high) keeps odometry close
    assert np.max(np.abs(err[~fixed])) < 12.0
    assert m.scale_error == pytest.approx(0.015, abs=0.004)
    assert m.fixes_refused == 0 and m.fixes_used > 400


def test_odometry_alone_drifts_without_the_scale_state():
    """Without fixes the 1.5 % odometer error accumulates: 120 m after 8 km (the baseline)."""
    profile = curvy_road()
    truth, matched, _ = drive(profile, outage=(100.0, 1e9))
    assert abs(matched[-1] - truth[-1]) > 60.0


def test_continuity_keeps_the_leg_on_a_hairpin():
    """
    Continuity keeps the match on its leg of a hairpin.

    The two legs run 30 m apart: fixes biased 20 m toward the other leg are nearer to it, but
    continuity keeps the truck on its own leg (a global nearest-point match would jump 2 km).
    """
    profile = hairpin_road()
    m = RoadMatcher(profile, SETTINGS)
    e_xy = local_xy_m(profile.lat_deg, profile.lon_deg, LAT0, LON0)
    for k in range(0, 1500, 1):  # 1.5 km on the outbound leg, a fix every 10 m
        x = float(k)
        m.odometry(x)
        if k % 10 == 0:
            bias = 20.0 if 800 <= k <= 1200 else 0.0
            east = float(np.interp(x, profile.distances_m, e_xy[0]))
            north = float(np.interp(x, profile.distances_m, e_xy[1])) + bias
            lat, lon = _to_latlon(east, north)
            nearest = m.project(float(lat), float(lon))
            if bias:
                assert nearest.chainage_m > 2000.0  # the other leg is nearer...
            m.fix(float(lat), float(lon))
            assert abs(m.chainage_m - x) < 15.0   # ...but the match stays on this one


def test_a_fix_off_the_road_is_refused():
    profile = curvy_road()
    m = RoadMatcher(profile, SETTINGS)
    lat, lon = _to_latlon(np.array(500.0), np.array(-500.0))  # 500 m off the start
    assert not m.fix(float(lat), float(lon)) and not m.matched and m.fixes_refused == 1


def test_without_positions_odometry_from_the_start():
    profile = RoadProfile.constant(5000.0, -0.05)
    m = RoadMatcher(profile, SETTINGS)
    m.odometry(120.0)    # the first reading sets the origin: the truck is at the start
    assert m.chainage_m == 0.0
    m.odometry(120.0 + 1000.0)
    assert m.chainage_m == pytest.approx(1000.0 / math.hypot(1.0, 0.05))
    assert not m.fix(30.0, 102.0)  # nothing to match a fix to
