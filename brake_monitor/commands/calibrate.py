# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor calibrate BAG... --out FILE.yaml``: fit the drum model to a truck's thermocouples.

Each bag is replayed once, blind (:func:`brake_monitor.replay.recording.record_bag`); then
two stages. Stage 1 (:mod:`brake_monitor.analysis.calibration_vehicle`): the engine-brake
scale, a vehicle parameter, from the force balance of the bags' service-brake-free windows
(GNSS altitude, no thermocouples; ``--vehicle-bags`` adds bags for it alone), combined with
the prior of its source (the bus's EEC3/ERC1 1 +- 0.05, a model's 1 +- 0.30). Stage 2:
``scipy.optimize.least_squares`` fits the drum model alone against the thermocouples
(:mod:`brake_monitor.analysis.calibration`) with that scale held: brake force share,
effective heat capacity and convection factor of each drum group, (``--fit-speed-law``)
Eq. 10's h1, the model's radiation / hub terms, and each bag's initial drum temperatures
(``--fit-engine-brake``: the scale fitted here too, one stage, as before). Prints per bag and
group MAE, RMSE and maximum error on the fitted and the ``--holdout`` bags, the fitted values
with their standard errors, the largest parameter correlations, and writes a
``--params-file`` YAML. A bad fit (too little braking, a parameter at its bound, a singular
Jacobian) is named on stderr and not written unless ``--force`` (exit status 1); two
parameters that trade (|rho| > 0.9: the bags determine their combination only) are named on
stderr, and the file is written.
"""

import math
import sys

HELP = "Fit the drum model (shares, heat capacity, convection, engine brake) to a truck's bags."


def add_arguments(parser):
    """Add the calibrate options."""
    parser.add_argument('bags', nargs='+', metavar='BAG',
                        help='ROS 2 bags with the CAN frames and drum thermocouples to fit')
    parser.add_argument('--out', required=True, metavar='FILE.yaml',
                        help='write the fitted parameters here (a --params-file YAML)')
    parser.add_argument('--holdout', nargs='+', default=[], metavar='BAG',
                        help='bags not fitted, only scored with the fitted parameters')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file of the truck (vehicle, drums, ...); '
                             'repeatable, the starting point of the fit')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic of the bags, with or without the '
                             'leading / (default: source.bag_topic of --params, from_can_bus)')
    parser.add_argument('--fit-speed-law', action='store_true',
                        help="also fit Eq. 10's h1 (thermal.convection_h1_per_kmh); needs "
                             'bags at several speeds')
    parser.add_argument('--min-rise', type=float, default=None, metavar='K',
                        help="least rise of the hottest group's thermocouples during a bag "
                             'for it to be fitted (default 20 K)')
    parser.add_argument('--force', action='store_true',
                        help='write the file even when the fit is bad (said on stderr)')
    parser.add_argument('--thermocouple-lag', type=float, default=0.0, metavar='S',
                        help="compare the model lagged by the thermocouples' first-order time "
                             'constant (s; the filter has drum.thermocouple_lag_s); default 0')
    parser.add_argument('--vehicle-bags', nargs='+', default=[], metavar='BAG',
                        help='more bags for stage 1 (the engine-brake scale from the force '
                             'balance of service-brake-free driving; no thermocouples needed)')
    parser.add_argument('--fixed-rolling', action='store_true',
                        help='stage 1 takes the rolling resistance as configured (Eq. 4); by '
                             'default it fits a factor on it beside the engine-brake scale '
                             '(reported, not applied), so that a wrong rolling law cannot '
                             'bias the scale: fuelled windows separate the two')
    parser.add_argument('--fit-engine-brake', action='store_true',
                        help='fit the engine-brake scale against the thermocouples with the '
                             'drum parameters (one stage, as before: it trades with the heat '
                             'capacities) instead of holding stage 1')
    parser.add_argument('--true-power', action='store_true',
                        help="simulated bags: feed the drum model the bag's truth/brake_power "
                             "instead of the replay's energy balance (the thermal model's "
                             'fidelity alone; the engine-brake scale is then not determined)')


def record_all(bags, params, topic, label, initial='ambient'):
    """Replay each bag blind once; return their BagRecordings (prints one line per bag)."""
    from brake_monitor.replay.recording import record_bag
    from brake_monitor.sources.paths import printable
    out = []
    for bag in bags:
        rec = record_bag(bag, params, topic, initial)
        n = sum(len(t) for t, _ in rec.thermocouples.values())
        print(f'{label} {printable(bag)}: {len(rec.inputs.time_s)} steps, '
              f'{len(rec.thermocouples)} thermocouples ({rec.thermocouple_source}, '
              f'{n} readings)')
        out.append(rec)
    return out


def use_true_power(inputs):
    """Set each FitInputs' power to its bag's truth/brake_power (InputError where none)."""
    from brake_monitor.errors import InputError
    for inp in inputs:
        if inp.truth_power_w is None:
            raise InputError(f'{inp.name}: --true-power needs a truth/brake_power topic '
                             '(a simulated bag)')
        inp.power_override_w = inp.truth_power_w
    print('drum model fed the true service-brake power (truth/brake_power) of each bag')


def vehicle_stage(inputs, fit_rolling=True):
    """
    Return ``((value, std) of the engine-brake scale to hold, report lines)``: stage 1.

    The force balance of the bags' service-brake-free windows
    (:func:`brake_monitor.analysis.calibration_vehicle.fit_vehicle`; ``fit_rolling``: with a
    factor on the rolling resistance beside the scale, as calibrate does by default),
    combined with the prior of the source of the engine braking (the bus or a model).
    """
    import numpy as np

    from brake_monitor.analysis import calibration_vehicle as cv
    vehicles = [i.vehicle for i in inputs if i.vehicle is not None]
    fit = cv.fit_vehicle(vehicles, fit_rolling) if vehicles else None
    energies = [abs(float(np.sum(v.engine_brake_force_n[:-1] * v.speed_mps[:-1]
                                 * np.diff(v.time_s)))) for v in vehicles]
    total = sum(energies)
    measured = (sum(e * v.measured_fraction() for e, v in zip(energies, vehicles)) / total
                if total > 0 else 0.0)
    est = cv.combine_scale(fit, measured)
    lines = fit.lines() if fit is not None else ['stage 1: no bag']
    lines.extend(est.lines())
    return (est.value, est.std), lines


def trade_lines(result):
    """Return one stderr line per pair of fitted parameters that trade (|rho| > 0.9)."""
    return [f'brake-monitor calibrate: parameters trade: {a} and {b} (correlation '
            f'{rho:+.3f}): the bags determine their combination, not each'
            for a, b, rho in result.trades]


def format_trades(result, limit=8):
    """Return the lines of the correlation report: the largest |rho| of the parameters."""
    corr = result.correlation
    if corr is None or not len(corr):
        return []
    names = result.free_names
    pairs = [(names[a], names[b], float(corr[a, b])) for a in range(len(names))
             for b in range(a + 1, len(names))]
    pairs.sort(key=lambda p: -abs(p[2]))
    lines = ['parameter correlations (largest |rho| of the fitted parameters; > 0.9: they '
             'trade):']
    for a, b, rho in pairs[:limit]:
        mark = '  TRADE' if abs(rho) > 0.9 else ''
        lines.append(f'  {a:<34} {b:<34} {rho:+.3f}{mark}')
    return lines


def _unique_names(recordings):
    """Give recordings with the same file name distinct names (name, name#2, ...)."""
    seen = {}
    for rec in recordings:
        k = seen.get(rec.name, 0) + 1
        seen[rec.name] = k
        if k > 1:
            rec.name = rec.inputs.name = f'{rec.name}#{k}'


def format_fit(result, groups):
    """Return the report lines of a FitResult: errors per bag and group, fitted values."""
    lines = ['errors of the calibrated drum model (open loop) against the thermocouples, K:',
             f'  {"bag":<28} {"set":<8} {"group":<10} {"MAE":>6} {"RMSE":>6} {"max":>6} '
             f'{"n":>6}']
    for (bag, group), st in result.errors.items():
        kind = 'held-out' if bag in result.holdout else 'fit'
        lines.append(f'  {bag:<28} {kind:<8} {group:<10} {st.mae:6.2f} {st.rmse:6.2f} '
                     f'{st.max_abs:6.2f} {st.samples:6d}')
    for kind, holdout in (('fit', False), ('held-out', True)):
        for g in groups:
            errs = [st for (bag, grp), st in result.errors.items()
                    if grp == g and (bag in result.holdout) == holdout]
            if errs:
                n = sum(e.samples for e in errs)
                mae = sum(e.mae * e.samples for e in errs) / n
                rmse = math.sqrt(sum(e.rmse ** 2 * e.samples for e in errs) / n)
                worst = max(e.max_abs for e in errs)
                lines.append(f'  {"all " + kind + " bags":<28} {kind:<8} {g:<10} {mae:6.2f} '
                             f'{rmse:6.2f} {worst:6.2f} {n:6d}')
    lines.append('fitted parameters (+- standard error from the Jacobian; a lower bound, '
                 'the residuals are correlated in time):')
    for name, value, std in zip(result.names, result.values, result.std_errors):
        lines.append(f'  {name:<44} {value:12.5g} +- {std:.3g}')
    for bag, init in result.initial_c.items():
        temps = ', '.join(f'{g} {t:.1f}' for g, t in zip(groups, init))
        lines.append(f'  initial drum temperatures of {bag} (not written): {temps} degC')
    for bag, e in result.braking_energy_mj.items():
        lines.append(f'  {bag}: service-brake energy {e:.1f} MJ, thermocouples rose by up '
                     f'to {result.max_rise_k[bag]:.0f} K')
    lines.append(f'  cost {result.cost:.4g}, {result.nfev} model evaluations of the '
                 f'least-squares iterations, Jacobian condition number '
                 f'{result.condition_number:.3g}')
    if getattr(result, 'engine_brake_held', False):
        lines.append("  calibration.engine_brake_scale held at stage 1 (its +- is stage 1's)")
    lines.extend(format_trades(result))
    return lines


def run(args):
    """Record, fit, report; write the parameter file unless the fit is bad (or --force)."""
    from pathlib import Path

    from brake_monitor.analysis import calibration as cal
    from brake_monitor.errors import ConfigError
    from brake_monitor.settings.files import load_parameters
    from brake_monitor.settings.model import load_config
    from brake_monitor.sources.paths import atomic_output, printable
    if args.min_rise is not None and not args.min_rise >= 0.0:
        raise ConfigError('--min-rise', f'{args.min_rise:g} K must not be negative')
    config = load_config(args.params)
    model = load_parameters(args.params).for_node('estimator')['drum.thermal_model']
    if model not in ('paper', 'paper_radiation', 'two_node'):
        raise ConfigError('drum.thermal_model', 'calibrate fits the paper model, '
                          f"paper_radiation or two_node, not '{model}'")
    lag_s = getattr(args, 'thermocouple_lag', 0.0) or 0.0
    if not 0.0 <= lag_s <= 60.0:
        raise ConfigError('--thermocouple-lag', f'{lag_s:g} s is outside 0-60 s')
    fitted = record_all(args.bags, args.params, args.topic, 'fit')
    held = record_all(args.holdout, args.params, args.topic, 'held-out')
    _unique_names(fitted + held)
    if getattr(args, 'true_power', False):
        use_true_power([r.inputs for r in fitted + held])
    hold, stage1_lines = None, []
    if not getattr(args, 'fit_engine_brake', False) and not getattr(args, 'true_power', False):
        more = record_all(getattr(args, 'vehicle_bags', None) or [], args.params, args.topic,
                          'stage 1')
        hold, stage1_lines = vehicle_stage([r.inputs for r in fitted + more],
                                           not getattr(args, 'fixed_rolling', False))
    result = cal.fit(config, [r.inputs for r in fitted], [r.inputs for r in held],
                     fit_h1=args.fit_speed_law,
                     model_name=model,
                     min_rise_k=cal.MIN_RISE_K if args.min_rise is None else args.min_rise,
                     lag_s=lag_s, hold_engine_brake=hold)
    for line in stage1_lines:
        print(line)
    for line in format_fit(result, config.drums.names):
        print(line)
    for line in trade_lines(result):
        print(line, file=sys.stderr)
    for problem in result.problems:
        print(f'brake-monitor calibrate: bad fit: {problem}', file=sys.stderr)
    if result.problems and not args.force:
        print(f'brake-monitor calibrate: {printable(args.out)} not written (bad fit; '
              '--force writes it anyway)', file=sys.stderr)
        return 1
    header = ['brake-monitor calibrate: drum model fitted to the thermocouples of',
              *[f'  {printable(b)}' for b in args.bags],
              *([f'  (held out: {", ".join(printable(b) for b in args.holdout)})']
                if args.holdout else []),
              'load with --params (commands) or --params-file (nodes) after the truck file',
              *[f'{n}: {v:.5g} +- {s:.3g}'
                for n, v, s in zip(result.names, result.values, result.std_errors)],
              *[f'service-brake energy of {b}: {e:.1f} MJ'
                for b, e in result.braking_energy_mj.items()],
              *[line.strip() for line in stage1_lines],
              *([f'BAD FIT, written with --force: {p}' for p in result.problems])]
    text = cal.parameters_yaml(config, result, header)
    try:
        with atomic_output(Path(args.out)) as tmp:
            tmp.write_text(text, encoding='utf-8')
    except OSError as err:
        from brake_monitor.errors import InputError
        raise InputError(f'{printable(args.out)}: cannot write: {err.strerror}') from None
    load_parameters([*args.params, args.out])  # the file loads as every command loads it
    print(f'parameters: {printable(args.out)}')
    return 0
