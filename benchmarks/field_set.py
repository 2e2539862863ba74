# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The field set: bags of one simulated truck that is not the package's model (FIELD_SET.md).

``python benchmarks/field_set.py --out DIR`` writes, for the field truck of
``benchmarks/field_truck.yaml`` simulated with the independent truth
(:mod:`brake_monitor.sim.truth`):

- ``DIR/<bag>/``: a ROS 2 bag (MCAP) as ``ros2 bag record`` names its topics
  (``/from_can_bus``, ``/test_rig/drum_temperature/<group>_<k>``, ``/truth/...``), with the
  thermocouples on their topics and on the CAN bus (proprietary PGN);
- ``DIR/<bag>_blind/``: the same recording without any thermocouple (no test_rig topics, no
  thermocouple PGN); every other frame identical;
- ``DIR/truth.yaml``: the truck's true parameters (engine maps, road-load law, every drum's and
  hub's values, group equivalents of the estimator's parameters) and each bag's conditions;
- ``DIR/profiles/<route>.csv``: the routes (chainage and elevation, the simulator's input);
- ``DIR/profiles/<bag>.csv``: each drive's road as a survey gives it (issue 9): the route
  with the bag's GNSS alignment (``lat``, ``lon``) and a surveyed grade error
  (:data:`SURVEY_GRADE_STD`), the user's ``grade.profile.file`` of ``field_eval.py
  --profiles``.

The bags are one truck's day (issue 9): the routes driven in :data:`DAY` order with parked
stops between them; the first drive starts cold after the night, each later one with the
drums and hubs the drive before left, cooled over the stop by the simulator's own truth
(:func:`brake_monitor.sim.thermal.cool_parked`); every descent ends with a run-out of gentle
road, so that the data hold cooling. The recordings carry the day's clock (the logger's
start time) and the truck's VIN. ``--legacy`` writes the earlier set instead (independent
drives, each starting with warm drums, no run-outs).

``--only NAME`` (repeatable) writes some bags, ``--no-blind`` skips the blind variants.
"""

from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass, replace
import math
from pathlib import Path
import sys
import time
from typing import Any

from brake_monitor.settings.model import load_config
from brake_monitor.sim.driver import Ambient, DriverSettings
from brake_monitor.sim.engine import EngineMaps
from brake_monitor.sim.profiles import Block, builtin_profile, BUILTIN_PROFILES, \
    surveyed_elevation_m, synthetic_profile, write_profile_csv
from brake_monitor.sim.roadload import RoadLoadLaw
from brake_monitor.sim.thermal import cool_parked, HubSettings, TruthHubs
from brake_monitor.sim.truck import SimResult, simulate, TruckSettings
from brake_monitor.sim.truth import IndependentTruth
from brake_monitor.sim.writer import DEFAULT_START_TIME_S, FieldLogger, LoggerSettings
import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
VEHICLE_YAML = HERE / 'field_truck.yaml'

#: The field truck's own laws (chosen; a 10.8 l engine with a decompression brake).
FIELD_TRUTH = IndependentTruth(
    engine=EngineMaps(displacement_l=10.8, fmep_bar=(1.0, 0.30, 0.12), warmup_extra=0.06,
                      accessory_nm=24.0, compressor_nm=34.0,
                      compression_nm_per_kw=(0.0, 0.5, 1.9, 3.0, 3.6, 3.8, 3.7, 3.4)),
    road=RoadLoadLaw(rolling_c0=0.0055, rolling_c2_per_kmh2=4.5e-7, yaw_drag_per_rad2=6.5),
    hubs=HubSettings())
TRUCK_SEED = 4401  # the truck's own draws (drums, hubs): the same truck in every bag

#: Routes: blocks of sim.profiles.synthetic_profile (or a built-in profile), start elevation.
ROUTES: dict[str, dict[str, Any]] = {
    'descent7k': {'blocks': (Block('descent7k', 7000.0, 455.0, 0.005, (400.0, 900.0)),),
                  'start_m': 1350.0, 'description': '7.0 km at 6-7 % (mean -6.5 %), 455 m drop'},
    'pass': {'blocks': (Block('pass_climb', 5000.0, -200.0, 0.006, (400.0, 900.0)),
                        Block('pass_crest', 1500.0, 0.0, 0.008, (300.0, 700.0)),
                        Block('pass_descent', 8000.0, 420.0, 0.01, (400.0, 1000.0))),
             'start_m': 1100.0,
             'description': '5.0 km climb at +4 %, 1.5 km crest, 8.0 km descent at -5.25 %'},
    'steep_short': {'builtin': 'steep_short'},
    'g4218_section1': {'builtin': 'g4218_section1'},
}

#: The run-out after each route of the day (issue 9): gentle road on which the drums cool
#: (chosen: 3 km at -1.2 % mean, the valley floor after a mountain descent).
RUNOUT = Block('runout', 3000.0, 36.0, 0.004, (400.0, 900.0))
#: The lead-in before each route of the day that the recording starts moving on (issue 9):
#: gentle road, so that the estimator's grade has converged when the descent's braking
#: starts (chosen: 1.5 km at -1.0 % mean, 90-155 s at 35-60 km/h; the first drive starts from
#: rest and climbs 6.5 km before its descent, it has none).
LEADIN = Block('leadin', 1500.0, 15.0, 0.004, (400.0, 900.0))
VIN = 'YS2R4X20005399401'  # the field truck's VIN (VI PGN 65260, SPN 237; made up)
#: A surveyed profile's grade error (fraction) and its correlation length (m): ~0.1 % grade,
#: as grade.profile.grade_std assumes for a surveyed road (bench_grade_mass.py's surveyed
#: profile).
SURVEY_GRADE_STD = 0.001
SURVEY_CORRELATION_M = 200.0


@dataclass(frozen=True)
class FieldBag:
    """One drive of the field set: route, speed, seed and the conditions of the day."""

    name: str
    route: str
    speed_kmh: float
    seed: int
    ambient_c: float
    wind_speed_mps: float
    initial_drum_rise_k: float   # drums above ambient at the start (warm from earlier driving)
    initial_hub_rise_k: float


#: The earlier set (``--legacy``): independent drives, warm at the start, no run-outs.
LEGACY_BAGS = (
    FieldBag('descent7k_40', 'descent7k', 40.0, 11, 15.0, 3.0, 55.0, 30.0),
    FieldBag('descent7k_50', 'descent7k', 50.0, 12, 22.0, 5.0, 75.0, 40.0),
    FieldBag('pass_50', 'pass', 50.0, 13, 12.0, 2.0, 25.0, 15.0),
    FieldBag('steep_short_35', 'steep_short', 35.0, 14, 18.0, 4.0, 110.0, 55.0),
    FieldBag('g4218_s1_60', 'g4218_section1', 60.0, 15, 20.0, 3.0, 40.0, 25.0),
)


@dataclass(frozen=True)
class DayDrive:
    """One drive of the truck's day: the bag, and the parked stop before it (s)."""

    bag: FieldBag
    parked_before_s: float  # the first drive: the night (drums and hubs at ambient)
    from_rest: bool = False  # the recording starts parked (key on), then pulls away


#: The truck's day (chosen): cold after the night, then the routes with stops between them.
#: Drum rises in FieldBag are unused here (the drums carry over); the calibration bag is
#: descent7k_40 (the second drive). The first drive starts from rest (issue 9): the logger
#: records from key on, :data:`STANDSTILL_S` idling in neutral, then the pull-away.
DAY = (
    DayDrive(FieldBag('pass_50', 'pass', 50.0, 13, 12.0, 2.0, 0.0, 0.0), 10.0 * 3600.0,
             from_rest=True),
    DayDrive(FieldBag('descent7k_40', 'descent7k', 40.0, 11, 15.0, 3.0, 0.0, 0.0), 25 * 60.0),
    DayDrive(FieldBag('g4218_s1_60', 'g4218_section1', 60.0, 15, 20.0, 3.0, 0.0, 0.0),
             40 * 60.0),
    DayDrive(FieldBag('descent7k_50', 'descent7k', 50.0, 12, 22.0, 5.0, 0.0, 0.0), 15 * 60.0),
    DayDrive(FieldBag('steep_short_35', 'steep_short', 35.0, 14, 18.0, 4.0, 0.0, 0.0),
             8 * 60.0),
)
CALIBRATION_BAG = 'descent7k_40'
STANDSTILL_S = 60.0  # the first drive: a minute at rest after key on (air pressure builds up)
BAGS = tuple(d.bag for d in DAY)
DAY_START_S = DEFAULT_START_TIME_S  # the first drive's recording starts here (epoch s)


def route_profile(name: str, seed: int, runout: bool = False, lead_in: bool = False) -> Any:
    """
    Return the RoadProfile of route ``name``.

    ``runout``: with :data:`RUNOUT` after it; ``lead_in``: with :data:`LEADIN` before it (the
    start raised by its drop: the route itself at the same elevations; a block's grades
    depend only on its name and the seed, so the route's own grades are unchanged).
    """
    spec = ROUTES[name]
    tail = (RUNOUT,) if runout else ()
    head = (LEADIN,) if lead_in else ()
    rise = LEADIN.drop_m if lead_in else 0.0
    words = (f'{LEADIN.length_m / 1000.0:g} km lead-in, ' if lead_in else '')
    if 'builtin' in spec:
        if not runout and not lead_in:
            return builtin_profile(spec['builtin'], seed=1)
        blocks, start, options = BUILTIN_PROFILES[spec['builtin']]
        options = {**options, 'description': words + options['description']
                   + (', then a 3 km run-out' if runout else '')}
        return synthetic_profile(name, head + tuple(blocks) + tail, start + rise, 1, **options)
    description = words + spec['description'] + (', then a 3 km run-out' if runout else '')
    return synthetic_profile(name, head + tuple(spec['blocks']) + tail, spec['start_m'] + rise,
                             seed=7, k_value_m=3000.0, description=description,
                             start_lat_deg=30.1, start_lon_deg=102.7, start_bearing_deg=60.0)


def truck_settings(bag: FieldBag, start: Any = None) -> TruckSettings:
    """
    Return the field truck's TruckSettings for ``bag`` (its start temperatures, wind).

    ``start``: ``(drum_c, hub_c)`` per drum, carried over from the drive before (the day);
    None: ``bag``'s rises above ambient (the legacy set).
    """
    hubs = replace(FIELD_TRUTH.hubs, initial_drum_rise_k=bag.initial_drum_rise_k,
                   initial_hub_rise_k=bag.initial_hub_rise_k)
    if start is not None:
        hubs = replace(hubs, initial_drum_c=tuple(float(x) for x in start[0]),
                       initial_hub_c=tuple(float(x) for x in start[1]))
    truth = replace(FIELD_TRUTH,
                    road=replace(FIELD_TRUTH.road, wind_speed_mps=bag.wind_speed_mps),
                    hubs=hubs)
    return TruckSettings(truth='independent', independent=truth, truck_seed=TRUCK_SEED)


def group_truth(result: SimResult) -> dict[str, Any]:
    """Return group equivalents of the estimator's parameters (sums / means over drums)."""
    d = result.drums
    total_gain = float(d.gain_n_per_kpa.sum())
    out: dict[str, Any] = {}
    for g in dict.fromkeys(d.group):
        js = [j for j, x in enumerate(d.group) if x == g]
        mass = float(d.mass_kg[js].mean())
        out[g] = {
            'drums': len(js),
            'brake_force_share': round(float(d.gain_n_per_kpa[js].sum()) / total_gain, 4),
            'drum_mass_kg_mean': round(mass, 3),
            'heat_capacity_j_per_k_at_20c_mean': round(mass * d.specific_heat_j_per_kg_k, 1),
            'convective_area_m2_mean': round(float(d.conv_area_m2[js].mean()), 4),
            'heat_into_drum_fraction_mean': round(float(d.heat_fraction[js].mean()), 4),
            'hA_w_per_k_at_40_kmh_mean': round(float((d.convection_h(40 / 3.6)
                                                      * d.conv_area_m2)[js].mean()), 2),
            'hA_w_per_k_at_60_kmh_mean': round(float((d.convection_h(60 / 3.6)
                                                      * d.conv_area_m2)[js].mean()), 2),
        }
    return out


def bag_truth(bag: FieldBag, result: SimResult, frames: int) -> dict[str, Any]:
    """Return what evaluation needs to know of one bag's drive."""
    p = result.profile
    temps = result.drum_temp_c
    groups: dict[str, list[int]] = {}
    for j, g in enumerate(result.drums.group):
        groups.setdefault(g, []).append(j)
    gmean = {g: temps[:, js].mean(axis=1) for g, js in groups.items()}
    hottest = max(gmean, key=lambda g: float(gmean[g].max()))
    return {
        'route': bag.route, 'profile': p.name, 'description': p.description,
        'length_m': round(p.length_m, 1), 'drop_m': round(p.drop_m, 2),
        'mean_grade': round(p.mean_grade, 5), 'speed_kmh': bag.speed_kmh, 'seed': bag.seed,
        'mass_kg': result.mass_kg, 'ambient_c_at_start': bag.ambient_c,
        'wind_speed_mps': bag.wind_speed_mps,
        'wind_from_deg': result.truth_parameters.get('wind_from_deg'),
        'duration_s': round(result.duration_s, 2), 'can_frames': frames,
        'start_drum_c': {g: round(float(v[0]), 2) for g, v in gmean.items()},
        'start_hub_c_mean': round(float(result.hub_temp_c[0].mean()), 2),
        'peak_drum_c': {g: round(float(v.max()), 2) for g, v in gmean.items()},
        'hottest_group': hottest,
        'peak_single_drum_c': round(float(temps.max()), 2),
        'gears': sorted(int(g) for g in np.unique(result.gear) if g > 0),
        'energy_mj': {k: round(v / 1e6, 3) for k, v in result.energy.items()},
    }


def plain(obj: Any) -> Any:
    """Return ``obj`` with tuples, numpy numbers and arrays as plain YAML values."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [plain(v) for v in obj.tolist()]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def write_surveyed_profile(profile: Any, logger: FieldLogger, path: Path, seed: int) -> None:
    """
    Write ``profile`` as a survey of the drive of ``logger`` gives it (CSV with positions).

    Elevation integrated from the true grade plus a Gauss-Markov grade error
    (:data:`SURVEY_GRADE_STD` over :data:`SURVEY_CORRELATION_M`, seeded by the bag), ``lat`` /
    ``lon`` of the logger's alignment (the GNSS track of the bag), every profile point.
    """
    x = profile.chainage_m
    z = surveyed_elevation_m(x, profile.grades, profile.elevation_m[0], SURVEY_GRADE_STD,
                             SURVEY_CORRELATION_M, seed)
    lat, lon, _ = logger.route.at(x)
    with open(path, 'w') as f:
        f.write('chainage_m,elevation_m,lat,lon\n')
        for row in zip(x, z, lat, lon):
            f.write('{:.3f},{:.4f},{:.8f},{:.8f}\n'.format(*row))


def hubs_of(result: SimResult) -> TruthHubs:
    """Return the truth's per-drum hubs of a drive (from its truth parameters)."""
    d = dict(result.truth_parameters['hubs'])
    return TruthHubs(**{k: (np.array(v, dtype=float) if isinstance(v, list) else v)
                        for k, v in d.items()})


def after_stop(result: SimResult, parked_s: float, ambient_c: float) -> tuple[Any, Any]:
    """Return ``(drum_c, hub_c)`` per drum after the drive of ``result``, then ``parked_s``."""
    drum, hub = cool_parked(result.drums, hubs_of(result), result.drum_temp_c[-1],
                            result.hub_temp_c[-1], ambient_c, parked_s)
    assert hub is not None  # two-node truth
    return drum, hub


def drives(legacy: bool) -> list[DayDrive]:
    """Return the drives to simulate, in order (the day, or the legacy set)."""
    if legacy:
        return [DayDrive(b, math.nan) for b in LEGACY_BAGS]
    return list(DAY)


def main(argv: Any = None) -> int:
    """Write the field set; print one line per bag and the total time."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', required=True, type=Path, help='folder to create the bags in')
    ap.add_argument('--only', action='append', default=[], metavar='NAME',
                    help=f'write only these bags ({", ".join(b.name for b in BAGS)}); the day '
                         'is simulated up to them all the same (the drums carry over)')
    ap.add_argument('--no-blind', action='store_true', help='no <bag>_blind variants')
    ap.add_argument('--legacy', action='store_true',
                    help='the earlier set: independent drives with warm drums, no run-outs')
    args = ap.parse_args(argv)
    plan = drives(args.legacy)
    names = [d.bag.name for d in plan]
    unknown = set(args.only) - set(names)
    if unknown:
        print(f'field_set: unknown bag {sorted(unknown)[0]!r}', file=sys.stderr)
        return 2
    wanted = [n for n in names if not args.only or n in args.only]
    clash = [args.out / n for n in wanted if (args.out / n).exists()]
    if clash:
        print(f'field_set: {clash[0]} exists already; not overwritten', file=sys.stderr)
        return 2
    if not args.legacy and args.only:  # the day up to the last bag asked for
        plan = plan[:max(names.index(n) for n in wanted) + 1]
    (args.out / 'profiles').mkdir(parents=True, exist_ok=True)
    config = load_config([VEHICLE_YAML])
    n_drums = sum(g.count for g in config.drums.groups)
    start = time.perf_counter()
    truth: dict[str, Any] = {'bags': {}}
    if not args.legacy:
        truth['day'] = {'order': [d.bag.name for d in DAY], 'calibration_bag': CALIBRATION_BAG,
                        'vin': VIN, 'start_time_s': DAY_START_S,
                        'runout': asdict(RUNOUT), 'lead_in': asdict(LEADIN)}
    previous: Any = None  # (SimResult, start time) of the drive before
    for k, drive in enumerate(plan):
        bag = drive.bag
        t0 = time.perf_counter()
        lead_in = not args.legacy and not drive.from_rest  # a recording that starts moving
        profile = route_profile(bag.route, bag.seed, runout=not args.legacy, lead_in=lead_in)
        if args.legacy:
            begin, logger_settings, temps = DEFAULT_START_TIME_S, LoggerSettings(), None
        else:
            if previous is None:  # after the night: drums and hubs at ambient
                begin = DAY_START_S
                temps = (np.full(n_drums, bag.ambient_c), np.full(n_drums, bag.ambient_c))
            else:
                begin = previous[1] + previous[0].duration_s + drive.parked_before_s
                temps = after_stop(previous[0], drive.parked_before_s, bag.ambient_c)
            logger_settings = LoggerSettings(start_time_s=begin, vin=VIN)
        settings = truck_settings(bag, temps)
        driver = DriverSettings(start_from_rest=True, standstill_s=STANDSTILL_S) \
            if drive.from_rest and not args.legacy else None
        result = simulate(profile, config, speed_kmh=bag.speed_kmh, truck=settings,
                          ambient=Ambient(temperature_c=bag.ambient_c), seed=bag.seed,
                          driver=driver)
        previous = (result, begin)
        if bag.name not in wanted:
            print(f'{bag.name}: simulated for the day (not written)', flush=True)
            continue
        write_profile_csv(profile, args.out / 'profiles' / f'{bag.route}.csv')
        logger = FieldLogger(result, logger_settings)
        n = logger.write_bag(args.out / bag.name, leading_slash=True)
        write_surveyed_profile(profile, logger, args.out / 'profiles' / f'{bag.name}.csv',
                               bag.seed)
        if not args.no_blind:
            logger.blind().write_bag(args.out / f'{bag.name}_blind', leading_slash=True)
        info = bag_truth(bag, result, n)
        info['start_time_s'] = begin
        if not args.legacy:
            info['day_order'] = k + 1
            info['parked_before_s'] = drive.parked_before_s
            info['starts_from_rest'] = drive.from_rest
            info['standstill_s'] = STANDSTILL_S if drive.from_rest else 0.0
            info['lead_in_m'] = LEADIN.length_m if lead_in else 0.0
            info['start_hub_c'] = {g: round(float(np.mean([h for h, gg in zip(
                result.hub_temp_c[0], result.drums.group) if gg == g])), 2)
                for g in dict.fromkeys(result.drums.group)}
        truth['bags'][bag.name] = info
        if 'truck' not in truth:
            truth['truck'] = {
                'vehicle_file': VEHICLE_YAML.name, 'truth': 'independent',
                'truck_seed': TRUCK_SEED, 'vehicle': asdict(config.vehicle),
                'groups': group_truth(result),
                'own_laws': asdict(replace(FIELD_TRUTH, hubs=replace(
                    FIELD_TRUTH.hubs, initial_drum_c=None, initial_hub_c=None))),
                'tabulated': {k: v for k, v in result.truth_parameters.items()
                              if k not in ('wind_from_deg', 'hubs')},
                'drums': result.drums.as_dict(),
                'hubs': result.truth_parameters.get('hubs'),
                'brake_gain_n_per_kpa': settings.brake_gain_n_per_kpa,
                'logger_errors': {k: v for k, v in asdict(logger.s).items() if k in (
                    'wheel_speed_error', 'tacho_speed_error', 'ambient_offset_c',
                    'mass_estimate_error', 'friction_error_pct', 'retarder_torque_error',
                    'indicated_torque_error', 'thermocouple_tau_s',
                    'thermocouple_offset_sigma_c')},
            }
        print(f'{bag.name}: {info["description"]}, {bag.speed_kmh:g} km/h, '
              f'{result.duration_s:.0f} s, {n} frames, hottest {info["hottest_group"]} '
              f'{info["start_drum_c"][info["hottest_group"]]:.0f} -> '
              f'{info["peak_drum_c"][info["hottest_group"]]:.0f} degC '
              f'({time.perf_counter() - t0:.1f} s)', flush=True)
    path = args.out / 'truth.yaml'
    if path.exists() and args.only:
        old = yaml.safe_load(path.read_text()) or {}
        old.setdefault('bags', {}).update(truth['bags'])
        truth = {**old, 'truck': truth.get('truck', old.get('truck'))}
    path.write_text('# True parameters of the field truck and of each bag (field_set.py).\n'
                    + yaml.safe_dump(plain(truth), sort_keys=False, width=99))
    print(f'{len(wanted)} bags{"" if args.no_blind else " (+ blind variants)"} in '
          f'{args.out}, {time.perf_counter() - start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
