# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor simulate``: a truck descending a road profile, recorded as a field-test bag.

Simulates the truth truck (:mod:`brake_monitor.sim.truck`) driven by the PID driver
(:mod:`brake_monitor.sim.driver`) on a built-in or CSV profile and writes what the data logger
records (:mod:`brake_monitor.sim.writer`): a ROS 2 bag (MCAP, or sqlite3) with raw J1939 frames
on ``from_can_bus``, drum thermocouples and the truth, or a candump ``-l`` log file.
"""

from datetime import datetime
from pathlib import Path
import sys

from brake_monitor.errors import ConfigError, InputError

HELP = 'Simulate a truck descending a road profile and write a field-test bag or CAN log.'


def add_arguments(parser):
    """Add the simulate options."""
    from brake_monitor.sim.profiles import BUILTIN_PROFILES
    parser.add_argument('--profile', default='steep_short', metavar='NAME|CSV',
                        help=f'built-in profile ({", ".join(BUILTIN_PROFILES)}) or a CSV file '
                             'with columns chainage_m, elevation_m (default: steep_short)')
    parser.add_argument('--vehicle', action='append', default=[], metavar='YAML',
                        help='vehicle parameter file (ROS params YAML, like config/vehicle.yaml);'
                             ' repeatable, later files win')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='more parameter files (e.g. j1939.* proprietary PGNs); repeatable')
    parser.add_argument('--speed', type=float, metavar='KMH',
                        help="driver's target speed (km/h; default: the profile's, 60 on "
                             'the G4218 sections, 40 on steep_short)')
    parser.add_argument('--out', required=True, metavar='PATH',
                        help='bag folder to create (a path ending in .mcap: one MCAP file), '
                             'or log file with --format candump')
    parser.add_argument('--format', choices=('bag', 'candump'), default='bag',
                        help='ROS 2 bag (default) or candump -l log file')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                        help='bag storage (default: mcap)')
    parser.add_argument('--no-compress', action='store_true',
                        help='write MCAP chunks uncompressed (default: zstd)')
    parser.add_argument('--seed', type=int, default=1, help='random seed (default: 1)')
    parser.add_argument('--duration', type=float, metavar='S',
                        help='stop after S seconds (default: at the end of the profile)')
    parser.add_argument('--eec1-period', type=float, metavar='S',
                        help='fixed EEC1 period (s; default: engine-speed dependent 10-20 ms)')
    parser.add_argument('--frame-rate-scale', type=float, default=1.0, metavar='X',
                        help='multiply every PGN rate by X (default: 1)')
    parser.add_argument('--rate', type=float, default=0.0, metavar='FPS',
                        help='add background traffic (other ECUs, proprietary frames) until the '
                             'bus carries FPS frames per second (default: none); at most what '
                             '--bitrate carries (1,812 / 3,623 / 7,246 frames/s)')
    parser.add_argument('--bitrate', type=int, default=250000, choices=(250000, 500000, 1000000),
                        help="the logger bus's bit rate (bit/s; default 250000, J1939-11)")
    parser.add_argument('--truth', choices=('paper', 'independent'), default='paper',
                        help="the truck's laws: 'independent' (its own engine friction, "
                             'compression brake, road loads, drum and hub nodes, warm drums; '
                             "EEC3 + ERC1 on the bus, as benchmarks/field_set.py) or 'paper' "
                             "(Table 6, Eq. 3-5, one node per drum: the estimator's own "
                             'models; default, the bundled bag and the tests)')
    parser.add_argument('--start-time', metavar='ISO|EPOCH',
                        help='time of the first frame (default: 2025-05-20T02:00:00Z)')
    parser.add_argument('--ambient', type=float, metavar='DEGC',
                        help='air temperature at the start of the road (default: 18)')
    parser.add_argument('--retarder-nm', type=float, default=0.0, metavar='NM',
                        help='fit a driveline retarder of this torque at the propshaft '
                             '(default: none, as in the paper)')
    parser.add_argument('--ideal-sensors', action='store_true',
                        help='no sensor errors, noise, lag or GNSS outages')
    parser.add_argument('--no-gnss-outages', action='store_true', help='GNSS fix in tunnels too')
    parser.add_argument('--no-thermocouple-pgn', action='store_true',
                        help='thermocouples on their ROS topics only, not on the CAN bus')
    parser.add_argument('--truth-csv', metavar='CSV', help='also write the truth as CSV')
    parser.add_argument('--dt', type=float, default=0.05, metavar='S',
                        help='physics step (s; default: 0.05)')
    parser.add_argument('--vin', type=_vin, default='', metavar='VIN',
                        help='the engine ECU sends this VIN (VI, PGN 65260, by BAM) 1 s after '
                             'the start, as it answers a request')
    parser.add_argument('--quiet', action='store_true', help='no progress bar, no summary')


def _start_time(text):
    from brake_monitor.sim.writer import DEFAULT_START_TIME_S
    if text is None:
        return DEFAULT_START_TIME_S
    try:
        return float(text)
    except ValueError:
        pass
    try:
        stamp = datetime.fromisoformat(text.replace('Z', '+00:00'))
    except ValueError:
        raise ConfigError('--start-time', f'{text!r} is neither an ISO time nor epoch '
                          'seconds') from None
    if stamp.tzinfo is None:
        raise ConfigError('--start-time', f'{text!r} has no time zone (add Z or +08:00)')
    return stamp.timestamp()


def _check(args, vehicle):
    def bad(option, problem):
        raise ConfigError(option, problem)

    if args.speed is not None and not 10.0 <= args.speed <= vehicle.max_speed_kmh:
        bad('--speed', f'{args.speed:g} km/h is outside 10..{vehicle.max_speed_kmh:g} '
                       '(vehicle.max_speed_kmh)')
    if args.duration is not None and not args.duration > 0.0:
        bad('--duration', f'{args.duration:g} s must be positive')
    if args.eec1_period is not None and not 0.005 <= args.eec1_period <= 0.05:
        bad('--eec1-period', f'{args.eec1_period:g} s is outside 0.005..0.05 (J1939-71: '
                             '10-50 ms)')
    if not 0.0 < args.frame_rate_scale <= 10.0:
        bad('--frame-rate-scale', f'{args.frame_rate_scale:g} is outside 0..10')
    if not args.rate >= 0.0:
        bad('--rate', f'{args.rate:g} frames/s must not be negative')
    from brake_monitor.sim.writer import check_bus_load
    check_bus_load(args.rate, args.bitrate, option='--rate')
    if not 0.001 <= args.dt <= 0.2:
        bad('--dt', f'{args.dt:g} s is outside 0.001..0.2')
    if not args.retarder_nm >= 0.0:
        bad('--retarder-nm', f'{args.retarder_nm:g} must not be negative')
    if args.ambient is not None and not -40.0 <= args.ambient <= 50.0:
        bad('--ambient', f'{args.ambient:g} deg C is outside -40..50')


def _progress(label, quiet):
    if quiet or not sys.stderr.isatty():
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=100, desc=label, unit='%', leave=False, file=sys.stderr)

    def update(fraction):
        bar.n = int(100 * fraction)
        bar.refresh()
    return update, bar


def _variant(args):
    """Return what the summary line adds for a non-default truth or bit rate."""
    parts = [f'{args.truth} truth'] if args.truth != 'paper' else []
    if args.bitrate != 250000:
        parts.append(f'{args.bitrate / 1000:g} kbit/s bus')
    return f' ({", ".join(parts)})' if parts else ''


def _vin(text):
    """Return ``text`` if it can be sent as SPN 237 (printable ASCII, no '*'); '' = none."""
    import argparse
    if not text:
        return text
    from brake_monitor.j1939.identification import vi_payload
    try:
        vi_payload(text)
    except (ValueError, UnicodeEncodeError) as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def run(args):
    """Simulate, then write the bag or log; print a one-line summary."""
    from brake_monitor.settings.model import load_config
    from brake_monitor.j1939.config import load_j1939_config
    from brake_monitor.sim.driver import Ambient
    from brake_monitor.sim.profiles import get_profile
    from brake_monitor.sim.truck import simulate, TruckSettings
    from brake_monitor.sim.writer import FieldLogger, LoggerSettings
    from brake_monitor.sources.paths import printable

    files = list(args.vehicle) + list(args.params)
    config = load_config(files)
    j1939 = load_j1939_config(files)
    _check(args, config.vehicle)
    out = Path(args.out)
    if out.exists():
        raise InputError(f'{out}: exists already; not overwritten')
    if not out.parent.is_dir():
        raise InputError(f'{out}: folder {out.parent} does not exist')
    profile = get_profile(args.profile, seed=args.seed)
    ambient = Ambient(temperature_c=args.ambient) if args.ambient is not None else None
    truck = TruckSettings(retarder_max_torque_nm=args.retarder_nm, truth=args.truth)

    update, bar = _progress('simulate', args.quiet)
    result = simulate(profile, config, speed_kmh=args.speed, truck=truck, ambient=ambient,
                      seed=args.seed, dt_s=args.dt, duration_s=args.duration, progress=update)
    if bar is not None:
        bar.close()
    overrides = {'start_time_s': _start_time(args.start_time),
                 'eec1_period_s': args.eec1_period, 'rate_scale': args.frame_rate_scale,
                 'extra_rate_fps': args.rate, 'thermocouple_pgn': not args.no_thermocouple_pgn,
                 'bitrate': args.bitrate, 'vin': args.vin}
    if args.no_gnss_outages:
        overrides['gnss_outages'] = False
    settings = LoggerSettings.ideal(**overrides) if args.ideal_sensors else \
        LoggerSettings(**overrides)
    logger = FieldLogger(result, settings, j1939_config=j1939)
    update, bar = _progress('write', args.quiet)
    if args.format == 'candump':
        n = logger.write_candump(out, progress=update)
    else:
        n = logger.write_bag(out, storage=args.storage, compress=not args.no_compress,
                             progress=update)
    if bar is not None:
        bar.close()
    if args.truth_csv:
        logger.write_truth_csv(args.truth_csv)
    if not args.quiet:
        temps = result.drum_temp_c
        hot = int(temps.max(axis=0).argmax())
        v = result.speed_mps * 3.6
        print(f'{printable(out)}: {profile.name} ({profile.length_m / 1000:.2f} km, '
              f'{profile.drop_m:.1f} m drop), {result.duration_s:.1f} s, {n} frames '
              f'({n / result.duration_s:.0f}/s), speed {v.min():.1f}-{v.max():.1f} km/h, '
              f'hottest drum {result.drums.names[hot]} {temps[:, hot].max():.1f} degC'
              + _variant(args))
    return 0
