# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor assess``: the road designer's assessment of a planned profile.

For the trucks given (each ``--params`` file is one truck; default: the paper's 5-8 kW/t
trucks at 49 t), drum temperature along the profile with the paper's model and GSRS side by
side, where each reaches the warning and fade limits, and per grade section the critical
slope length (Eq. 16-18, Table 8; the paper's Eq. 19 / Table 9 beside it), the recommended
gear and maximum safe speed (the sign at the top of the grade) and GSRS's weight-specific
speed (:mod:`brake_monitor.analysis.assessment`).
"""

import csv
from pathlib import Path

from brake_monitor.analysis import assessment as asm
from brake_monitor.analysis import critical_length as cl
from brake_monitor.errors import ConfigError, InputError
from brake_monitor.estimation.road_match import load_road_profile
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
import numpy as np

HELP = ("Road designer's assessment of a road profile (CSV/GPX): drum temperature with the "
        'paper model and GSRS, limits, critical length, gear and safe speed per section.')


def add_arguments(parser):
    """Add the options of assess."""
    parser.add_argument('--profile', metavar='ROAD.csv|ROAD.gpx', required=True,
                        help='road profile: CSV (chainage_m, elevation_m, optional lat, lon, '
                        'section) or GPX track with elevations; a bare name is looked up in '
                        "the package's config/roads/ (g4218.csv)")
    parser.add_argument('--params', '--params-file', metavar='VEHICLE.yaml', action='append',
                        default=[],
                        help='one truck per file (ROS 2 --params-file YAML over the defaults: '
                        "vehicle.*, drums.*); default: the paper's 5-8 kW/t trucks at 49 t")
    parser.add_argument('--speed', metavar='KMH', type=float, default=60.0,
                        help='constant speed of the assessment (km/h; default 60, the G4218 '
                        'test speed)')
    parser.add_argument('--design-speed', metavar='KMH', type=int, choices=sorted(cl.TABLE8),
                        help='Table 8 design speed of the critical length (default '
                        'critical_length.design_speed_kmh)')
    parser.add_argument('--warning-c', metavar='DEGC', type=float,
                        help="warning limit (default the advisor's warning_temperature_c)")
    parser.add_argument('--csv', metavar='OUT.csv',
                        help='write the per-truck, per-section table as CSV')
    parser.add_argument('--trace-csv', metavar='OUT.csv',
                        help='write the temperatures along the road (both models) as CSV')
    parser.add_argument('--plot', metavar='OUT.png',
                        help='write the profile, temperatures, limits and signage (PNG)')


def _trucks(args):
    """Return (trucks, base config)."""
    for p in args.params:
        if not Path(p).is_file():
            raise ConfigError('--params', 'no such file', p)
    base = load_config()
    if not args.params:
        return asm.paper_trucks(base), base
    trucks = []
    for p in args.params:
        config = load_config([p])
        trucks.append(asm.truck_from_config(config, Path(p).stem))
    return trucks, trucks[0].config


def _limits(args, config):
    fade = config.drums.fade_temperature_c
    warning = args.warning_c
    if warning is None:
        warning = load_parameters(args.params).for_node('advisor').get(
            'warning_temperature_c', fade - 60.0)
    if not 0.0 < warning < fade:
        raise ConfigError('--warning-c', f'{warning:g} degC must lie between 0 and the fade '
                          f'limit {fade:g} degC')
    return float(warning), float(fade)


def _km(value):
    return '-' if value is None else f'{value / 1000:.2f}'


def _kmh(value):
    return '-' if value is None else f'{value:.0f}'


def format_report(profile, results, design, warning, fade):
    """Return the terminal report (list of lines)."""
    r0 = results[0]
    bottom, minimum, change = cl.TABLE8[design]
    lines = [
        f'Road {profile.name}: {profile.length_m / 1000:.3f} km, {profile.drop_m:.1f} m drop '
        f'(mean {profile.mean_grade * 100:.3f} %), {profile.source}',
        f'At {r0.speed_kmh:g} km/h held, each truck in its gear with the strongest engine '
        f'braking in range; warning limit {warning:g} degC, fade {fade:g} degC. Drum '
        'temperatures: hottest group, paper model (Eq. 7-11) | GSRS.',
        f'Critical length L: speed rises {minimum:g} -> {bottom:g} km/h on engine braking '
        f'alone (Eq. 16-18, Table 8 design speed {design} km/h); Eq. 19: Table 9 of the paper '
        "surface for the same speeds; '-': never (a steady state first).",
        '',
        f'{"truck":<10} {"kW":>5} {"gear":>4} {"peak paper":>10} {"peak GSRS":>9} '
        f'{"warn at km paper|GSRS":>22} {"fade at km paper|GSRS":>22}',
    ]
    for r in results:
        w = f'{_km(r.reaches_m("paper", warning))} | {_km(r.reaches_m("gsrs", warning))}'
        f = f'{_km(r.reaches_m("paper", fade))} | {_km(r.reaches_m("gsrs", fade))}'
        lines.append(f'{r.truck.name:<10} {r.truck.rated_power_kw:5.0f} {r.gear or "-":>4} '
                     f'{r.peak_paper_c:10.1f} {r.peak_gsrs_c:9.1f} {w:>22} {f:>22}')
    lines += ['', 'Per section (the sign at the top of the grade: gear and maximum safe speed '
              'below the warning limit; GSRS weight-specific speed beside it):']
    for k, sec in enumerate(asm.grade_sections(profile)):
        lines.append(f'  {sec.name}: {sec.slope_length_m / 1000:.3f} km along the road, '
                     f'{sec.drop_m:.3f} m drop, mean {sec.mean_grade * 100:.3f} %, steepest '
                     f'{sec.steepest_grade * 100:.2f} %; JTG D20 (mean descent above 2.5 %): '
                     f'length {"limited" if sec.jtg_d20_length_limited else "not limited"}')
        lines.append(f'    {"truck":<10} {"L m":>7} {"Eq.19 m":>8} {"longer?":>7} '
                     f'{"in degC":>7} {"peak paper":>10} {"peak GSRS":>9} {"sign":>18} '
                     f'{"GSRS WSS":>8}')
        for r in results:
            s = r.sections[k]
            longer = s.exceeds_critical(design)
            sign = (f'gear {s.safe_gear}, max {s.safe_speed_kmh:.0f} km/h'
                    if s.safe_speed_kmh is not None else 'no safe speed')
            lines.append(f'    {r.truck.name:<10} {asm.fmt_m(s.critical_length_m[design]):>7} '
                         f'{asm.fmt_m(s.eq19_length_m.get(design)):>8} '
                         f'{"-" if longer is None else ("yes" if longer else "no"):>7} '
                         f'{s.entry_paper_c:7.1f} {s.peak_paper_c:10.1f} {s.peak_gsrs_c:9.1f} '
                         f'{sign:>18} {_kmh(s.gsrs_weight_specific_speed_kmh):>8}')
    return lines


def _write(path, header, rows):
    from brake_monitor.sources.paths import atomic_output, printable
    try:
        with atomic_output(path) as temp, open(temp, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerows(rows)
    except OSError as err:
        raise InputError(f'{printable(path)}: cannot write: {err.strerror}') from None


def write_csv(path, results, design):
    """Write one row per truck and section: critical lengths, temperatures, the sign."""
    designs = sorted(cl.TABLE8)
    header = (['truck', 'rated_power_kw', 'mass_kg', 'speed_kmh', 'section', 'start_m',
               'end_m', 'slope_length_m', 'drop_m', 'mean_grade_percent',
               'jtg_d20_length_limited']
              + [f'critical_length_m_design_{d}_kmh' for d in designs]
              + [f'eq19_table9_length_m_design_{d}_kmh' for d in designs]
              + [f'longer_than_critical_design_{design}_kmh', 'entry_paper_c', 'peak_paper_c',
                 'peak_gsrs_c', 'sign_gear', 'sign_max_speed_kmh',
                 'gsrs_weight_specific_speed_kmh'])

    def cell(v, digits=1):
        return '' if v is None else f'{v:.{digits}f}'
    rows = []
    for r in results:
        for s in r.sections:
            sec = s.section
            rows.append([r.truck.name, f'{r.truck.rated_power_kw:g}', f'{r.truck.mass_kg:g}',
                         f'{r.speed_kmh:g}', sec.name, f'{sec.start_m:.1f}', f'{sec.end_m:.1f}',
                         f'{sec.slope_length_m:.1f}', f'{sec.drop_m:.3f}',
                         f'{sec.mean_grade * 100:.4f}', sec.jtg_d20_length_limited]
                        + [cell(s.critical_length_m[d]) for d in designs]
                        + [cell(s.eq19_length_m.get(d)) for d in designs]
                        + [s.exceeds_critical(design), f'{s.entry_paper_c:.2f}',
                           f'{s.peak_paper_c:.2f}', f'{s.peak_gsrs_c:.2f}', s.safe_gear or '',
                           cell(s.safe_speed_kmh, 0),
                           cell(s.gsrs_weight_specific_speed_kmh, 1)])
    _write(path, header, rows)


def write_trace_csv(path, profile, results):
    """Write the temperatures along the road: per truck and point, both models, every group."""
    groups = results[0].groups
    header = (['truck', 'chainage_m', 'distance_m', 'elevation_m']
              + [f'paper_{g}_c' for g in groups] + [f'gsrs_{g}_c' for g in groups])
    rows = []
    for r in results:
        z = profile.elevation_at(r.chainage_m)
        for k in range(len(r.distance_m)):
            rows.append([r.truck.name, f'{r.chainage_m[k]:.1f}', f'{r.distance_m[k]:.1f}',
                         f'{z[k]:.2f}'] + [f'{t:.2f}' for t in r.paper_c[k]]
                        + [f'{t:.2f}' for t in r.gsrs_c[k]])
    _write(path, header, rows)


def plot(path, profile, results, warning, fade):
    """Write the profile with signage, the temperatures of both models and the limits (PNG)."""
    from brake_monitor.replay.outputs import save_figure
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, (ax_z, ax_t, ax_v) = plt.subplots(3, 1, figsize=(12, 10), sharex=True,
                                           gridspec_kw={'height_ratios': [1.2, 2, 1]})
    x_km = profile.distances_m / 1000.0
    ax_z.plot(x_km, profile.elevation_m, color='0.3')
    sections = asm.grade_sections(profile)
    weakest = min(results, key=lambda r: r.truck.rated_power_kw)
    for k, sec in enumerate(sections):
        ax_z.axvline(sec.start_m / 1000.0, color='0.7', lw=0.8)
        s = weakest.sections[k]
        sign = (f'{weakest.truck.name}: gear {s.safe_gear}\nmax {s.safe_speed_kmh:.0f} km/h'
                if s.safe_speed_kmh is not None else f'{weakest.truck.name}: no safe speed')
        ax_z.annotate(f'{sec.name[:28]}\n{sec.mean_grade * 100:.2f} %\n{sign}',
                      (sec.start_m / 1000.0, float(profile.elevation_at(sec.start_m))),
                      fontsize=7, va='top', xytext=(3, -3), textcoords='offset points',
                      bbox={'boxstyle': 'round', 'fc': 'lightyellow', 'ec': '0.6'})
    ax_z.set_ylabel('elevation (m)')
    ax_z.set_title(f'{profile.name}: assessment at {results[0].speed_kmh:g} km/h')
    colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for k, r in enumerate(results):
        c = colors[k % len(colors)]
        ax_t.plot(r.chainage_m / 1000.0, np.max(r.paper_c, axis=1), color=c,
                  label=f'{r.truck.name} paper')
        ax_t.plot(r.chainage_m / 1000.0, np.max(r.gsrs_c, axis=1), color=c, ls='--',
                  label=f'{r.truck.name} GSRS')
        ax_v.step([s.section.start_m / 1000.0 for s in r.sections] + [profile.length_m / 1000],
                  [s.safe_speed_kmh or 0.0 for s in r.sections]
                  + [r.sections[-1].safe_speed_kmh or 0.0], where='post', color=c,
                  label=r.truck.name)
    ax_t.axhline(warning, color='orange', lw=1, label=f'warning {warning:g} degC')
    ax_t.axhline(fade, color='red', lw=1, label=f'fade {fade:g} degC')
    ax_t.set_ylabel('hottest drum group (degC)')
    ax_t.legend(fontsize=7, ncol=2)
    ax_v.set_ylabel('max safe speed (km/h)')
    ax_v.set_xlabel('chainage (km)')
    ax_v.legend(fontsize=7)
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


def run(args):
    """Run the assessment; print the table; write CSV/plot when asked. Return 0."""
    from brake_monitor.advice.lookahead import resolve_profile_path
    from brake_monitor.sources.paths import printable
    trucks, base = _trucks(args)
    profile = load_road_profile(resolve_profile_path(args.profile), base.road.max_abs_grade)
    warning, fade = _limits(args, base)
    design = args.design_speed
    if design is None:
        design = base.critical_length.design_speed_kmh if base.critical_length else 80
    results = asm.assess(trucks, profile, args.speed, warning, fade)
    print('\n'.join(format_report(profile, results, design, warning, fade)))
    if args.csv:
        write_csv(args.csv, results, design)
        print(f'table written to {printable(args.csv)}')
    if args.trace_csv:
        write_trace_csv(args.trace_csv, profile, results)
        print(f'temperatures written to {printable(args.trace_csv)}')
    if args.plot:
        plot(args.plot, profile, results, warning, fade)
        print(f'plot written to {printable(args.plot)}')
    return 0
