# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor critical-length``: the paper's critical slope length analysis (Eq. 16-19).

For each rated power (default 245/294/343/392 kW at 49 t, 5-8 kW/t) and descent grade
(default 1-12 %): the steady-state speed on engine braking alone, the critical slope length of
every Table 8 design speed, the speed-distance surface and its Eq. 19 fit beside Table 9.
"""

import csv
from dataclasses import replace
from pathlib import Path

from brake_monitor.analysis import critical_length as cl
from brake_monitor.errors import ConfigError, InputError
from brake_monitor.settings.model import load_config
import numpy as np

HELP = ('Critical slope length on engine braking alone (paper Eq. 16-19): table, CSV, '
        'Figure 10 plot, Eq. 19 fit beside Table 9.')


def add_arguments(parser):
    """Add the options of critical-length."""
    parser.add_argument('--params', '--params-file', metavar='FILE', action='append', default=[],
                        help='parameter file (ROS 2 --params-file YAML) over the defaults; '
                        'repeatable, later files win')
    parser.add_argument('--csv', metavar='FILE', help='write the table as CSV')
    parser.add_argument('--points-csv', metavar='FILE',
                        help='write the speed-distance surface points as CSV')
    parser.add_argument('--plot', metavar='FILE.png',
                        help='write the 3-D speed-distance-slope surfaces (like Figure 10)')
    parser.add_argument('--powers-kw', metavar='KW', type=float, nargs='+',
                        help='rated powers (default critical_length.powers_kw)')
    parser.add_argument('--grades-percent', metavar='PCT', type=float, nargs='+',
                        help='descent grades in %%, positive (default '
                        'critical_length.grades_percent)')
    parser.add_argument('--gear', type=int, help='gear held (default critical_length.gear)')


def _settings(config, args):
    s = config.critical_length
    if s is None:
        raise ConfigError('critical_length', 'no critical_length settings in the parameters')
    changes = {}
    if args.powers_kw:
        bad = [p for p in args.powers_kw if not 50.0 <= p <= 800.0]
        if bad:
            raise ConfigError('--powers-kw', f'{bad[0]} is outside 50-800 kW')
        changes['powers_kw'] = tuple(args.powers_kw)
    if args.grades_percent:
        bad = [g for g in args.grades_percent if not g > 0]
        if bad:
            raise ConfigError('--grades-percent', f'{bad[0]} is not a descent grade (give '
                              'positive %)')
        changes['grades_percent'] = tuple(args.grades_percent)
    if args.gear is not None:
        config.vehicle.gear_ratio(args.gear)
        changes['gear'] = args.gear
    return replace(s, **changes)


def analyse(config, settings):
    """Return ``[(TruckAnalysis, comparison_or_None), ...]`` for every rated power."""
    results = []
    for power in settings.powers_kw:
        analysis = cl.analyse_truck(config, power, settings=settings)
        results.append((analysis, cl.compare_with_table9(analysis)))
    return results


def _fmt(value, digits=0, none='-'):
    return none if value is None else f'{value:.{digits}f}'


def format_report(config, settings, results):
    """Return the terminal report (list of lines)."""
    v = config.vehicle
    bottom, minimum, change = cl.TABLE8[settings.design_speed_kmh]
    lines = [
        f'Critical slope length on engine braking alone (Eq. 16-18): {settings.mass_kg / 1000:g}'
        f' t, gear {settings.gear} (i_g {v.gear_ratio(settings.gear):g}, i_0 '
        f'{v.final_drive_ratio:g}), drag area C S {v.drag_coefficient * v.frontal_area_m2:.2f}'
        f' m^2, Table 6 2,200 rpm row {config.engine_brake.table6_2200_row}.',
        f'L = distance over which the speed rises {minimum:g} -> {bottom:g} km/h (Table 8, '
        f'design speed {settings.design_speed_kmh} km/h, change {change:g} km/h); '
        "'unlimited': a steady state is reached first.",
        f"V_ss = steady-state speed from {settings.initial_speed_kmh:g} km/h ('-': none, the "
        "truck keeps accelerating or slows to a stop; '*': engine outside Table 6 rows).",
        '',
    ]
    head = f'{"grade %":>7}' + ''.join(
        f' | {a.rated_power_kw:5.0f} kW {a.power_to_weight_kw_per_t:3.1f} kW/t'
        for a, _ in results)
    lines += [head, f'{"":>7}' + ''.join(f' | {"V_ss km/h":>9} {"L m":>9}' for _ in results)]
    for i, slope in enumerate(results[0][0].slopes):
        cells = []
        for a, _ in results:
            vss = a.steady_state_kmh[i]
            mark = '*' if vss is not None and not a.steady_state_in_range[i] else ' '
            length = a.critical_length_m[settings.design_speed_kmh][i]
            cells.append(f' | {_fmt(vss, 1):>8}{mark} {_fmt(length, 0, "unlimited"):>9}')
        lines.append(f'{slope * 100:7.2f}' + ''.join(cells))
    lines += ['', 'Eq. 19 fit f(x, y) = P00 + P10 x + P01 y + P20 x^2 + P11 x y  (x = descent '
              'slope fraction, y = speed km/h, f = distance m), ours beside Table 9:',
              f'{"truck":>16} {"P00":>10} {"P10":>11} {"P01":>9} {"P20":>11} {"P11":>10} '
              f'{"R^2":>7} {"RMSE m":>8} {"points":>6}']
    for a, cmp in results:
        c = a.fit.coefficients
        lines.append(f'{a.rated_power_kw:6.0f} kW  ours {c[0]:10.2f} {c[1]:11.1f} {c[2]:9.3f} '
                     f'{c[3]:11.1f} {c[4]:10.3f} {a.fit.r2:7.4f} {a.fit.rmse_m:8.1f} '
                     f'{a.fit.points:6d}')
        if cmp is not None:
            t = cmp['table9']
            lines.append(f'{a.power_to_weight_kw_per_t:4.1f} kW/t T.9 {t[0]:10.2f} {t[1]:11.1f} '
                         f'{t[2]:9.3f} {t[3]:11.1f} {t[4]:10.3f} {t[5]:7.4f} {t[6]:8.1f}')
            lines.append(f'{"":>16} Table 9 surface vs our distances: RMS {cmp["rms_m"]:.0f} m'
                         f' ({cmp["relative"] * 100:.0f} % of our mean '
                         f'{cmp["mean_distance_m"]:.0f} m); vs our fit: RMS '
                         f'{cmp["rms_fit_m"]:.0f} m')
        if a.out_of_range_points:
            lines.append(f'{"":>16} {a.out_of_range_points} of {a.fit.points} points with the '
                         'engine outside the Table 6 rows (edge row used)')
    return lines


def write_csv(path, settings, results):
    """Write one row per truck and grade: V_ss and the critical length of each design speed."""
    from brake_monitor.sources.paths import atomic_output, printable
    designs = sorted(cl.TABLE8)
    try:
        with atomic_output(path) as temp, open(temp, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(['rated_power_kw', 'power_to_weight_kw_per_t', 'grade_percent', 'gear',
                        'steady_state_speed_kmh', 'steady_state_in_fitted_range']
                       + [f'critical_length_m_design_{d}_kmh' for d in designs])
            for a, _ in results:
                for i, slope in enumerate(a.slopes):
                    vss = a.steady_state_kmh[i]
                    w.writerow([f'{a.rated_power_kw:g}', f'{a.power_to_weight_kw_per_t:.4g}',
                                f'{slope * 100:g}', settings.gear, _fmt(vss, 3, ''),
                                '' if vss is None else a.steady_state_in_range[i]]
                               + [_fmt(a.critical_length_m[d][i], 2, '') for d in designs])
    except OSError as err:
        raise InputError(f'{printable(path)}: cannot write: {err.strerror}') from None


def write_points_csv(path, results):
    """Write the surface points (power, grade, speed, distance)."""
    from brake_monitor.sources.paths import atomic_output, printable
    try:
        with atomic_output(path) as temp, open(temp, 'w', newline='') as f:
            w = csv.writer(f)
            w.writerow(['rated_power_kw', 'grade_percent', 'speed_kmh', 'distance_m'])
            for a, _ in results:
                for slope, speed, dist in a.points:
                    w.writerow([f'{a.rated_power_kw:g}', f'{slope * 100:g}', f'{speed:g}',
                                f'{dist:.3f}'])
    except OSError as err:
        raise InputError(f'{printable(path)}: cannot write: {err.strerror}') from None


def plot(path, results):
    """Write the Figure 10 look-alike: (a) fitted surfaces, (b) computed points (PNG)."""
    from brake_monitor.replay.outputs import save_figure
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 5.5))
    ax_a = fig.add_subplot(1, 2, 1, projection='3d')
    ax_b = fig.add_subplot(1, 2, 2, projection='3d')
    cmaps = ['viridis', 'plasma', 'cividis', 'magma']
    for k, (a, _) in enumerate(results):
        x, y, f = a.points.T
        xs = np.linspace(x.min(), x.max(), 30)
        ys = np.linspace(y.min(), y.max(), 30)
        gx, gy = np.meshgrid(xs, ys)
        ax_a.plot_surface(gx, gy, a.fit.predict(gx, gy), cmap=cmaps[k % 4], alpha=0.55,
                          linewidth=0)
        sc = ax_b.scatter(x, y, f, c=f, cmap=cmaps[k % 4], s=9, marker='o^sD'[k % 4],
                          label=f'{a.rated_power_kw:g} kW ({a.power_to_weight_kw_per_t:.0f} '
                          'kW/t)')
    for ax, title in ((ax_a, '(a) Eq. 19 fits'), (ax_b, '(b) computed points (Eq. 18)')):
        ax.set_xlabel('slope i')
        ax.set_ylabel('speed V (km/h)')
        ax.set_zlabel('distance (m)')
        ax.set_title(title)
    ax_b.legend(loc='upper left', fontsize=8)
    fig.colorbar(sc, ax=ax_b, shrink=0.6, pad=0.12, label='distance (m)')
    fig.suptitle('Truck downhill distance-speed-slope model on engine braking alone')
    try:
        save_figure(fig, path, dpi=110)
    finally:
        plt.close(fig)


def run(args):
    """Run the analysis; print the table; write CSV/plot when asked. Return 0."""
    from brake_monitor.sources.paths import printable
    for p in args.params:
        if not Path(p).is_file():
            raise ConfigError('--params', 'no such file', p)
    config = load_config(args.params)
    settings = _settings(config, args)
    results = analyse(config, settings)
    print('\n'.join(format_report(config, settings, results)))
    if args.csv:
        write_csv(args.csv, settings, results)
        print(f'table written to {printable(args.csv)}')
    if args.points_csv:
        write_points_csv(args.points_csv, results)
        print(f'surface points written to {printable(args.points_csv)}')
    if args.plot:
        plot(args.plot, results)
        print(f'plot written to {printable(args.plot)}')
    return 0
