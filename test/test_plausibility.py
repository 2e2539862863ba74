# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 8, implausible values: no value a bus can carry aborts a replay or spoils the estimate.

Real candump logs from ``brake-monitor simulate --format candump``, damaged as a truck or a
logger would (the issue's sed recipe, or frames re-encoded bit by bit from the signal table),
are replayed end to end: every estimate finite, the bad values dropped and counted per signal
(:mod:`brake_monitor.estimation.plausibility`), and the drum estimate within a stated bound of
the fault-free run.
"""

import dataclasses
import math
from pathlib import Path
import subprocess
import sys

from brake_monitor.advice.status import estimator_status, Level
from brake_monitor.commands.replay import format_summary, replay_to_outputs
from brake_monitor.errors import ConfigError
from brake_monitor.errors import EXIT_DATA_PROBLEMS
from brake_monitor.estimation.estimator import Estimator
from brake_monitor.estimation.plausibility import Plausibility, PlausibilityLimits
from brake_monitor.j1939.signals import SignalTable
from brake_monitor.measurement import Measurement
from brake_monitor.settings.files import load_parameters
import pytest

GROUPS = ('steer', 'drive', 'trailer')
_TABLE = SignalTable()


def _cli(*args, **kw):
    return subprocess.run([sys.executable, '-m', 'brake_monitor.cli', *args],
                          capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope='module')
def ok_log(tmp_path_factory):
    """Return a real 60 s candump log of the simulated descent (thermocouple PGN included)."""
    path = tmp_path_factory.mktemp('plausibility') / 'ok.log'
    r = _cli('simulate', '--format', 'candump', '--duration', '60', '--out', str(path),
             '--quiet')
    assert r.returncode == 0, r.stderr
    return path


@pytest.fixture(scope='module')
def fault_free(ok_log):
    return _replay(ok_log)


def _set_bits(payload, start_bit, length, raw):
    v = int.from_bytes(payload, 'little')
    mask = (1 << length) - 1
    v = (v & ~(mask << start_bit)) | ((raw & mask) << start_bit)
    return v.to_bytes(len(payload), 'little')


def _set_signal(pgn, sa, name, value):
    """Return an edit of a payload writing signal ``name`` of ``pgn`` (SPN unit) as encoded."""
    s = next(s for s in _TABLE.find(pgn, sa).signals if s.name == name)
    raw = round((value - s.offset) / s.scale)
    lo, hi = s.raw_limits()
    assert lo <= raw <= hi, f'{value} is not a valid {name}'
    return lambda payload: _set_bits(payload, s.start_bit, s.length, raw)


def _damage(src, dst, can_id, edits, t_from=0.0, t_to=math.inf, count=None):
    """Copy candump log ``src`` to ``dst``, editing frames of ``can_id`` in [t_from, t_to) s."""
    n, t0, out = 0, None, []
    for line in Path(src).read_text().splitlines(keepends=True):
        t = float(line[1:line.index(')')])
        t0 = t if t0 is None else t0
        head, data = line.rstrip('\n').rsplit('#', 1)
        wanted = count is None or n < count
        if head.endswith(f' {can_id}') and t_from <= t - t0 < t_to and wanted:
            payload = bytes.fromhex(data)
            for edit in edits:
                payload = edit(payload)
            line = f'{head}#{payload.hex().upper()}\n'
            n += 1
        out.append(line)
    Path(dst).write_text(''.join(out))
    assert n, f'no frame {can_id} edited'
    return n


def _replay(path, params=()):
    summary, pipeline, rows = replay_to_outputs(path, params, keep_rows=True)
    return summary, pipeline, rows


def _drums(rows):
    return [[r[f'drum_{g}_c'] for g in GROUPS] for r in rows]


def _assert_finite(rows):
    keys = [f'drum_{g}_{k}' for g in GROUPS for k in ('c', 'std_c')] + ['distance_m', 'grade']
    bad = [(r['time_s'], k) for r in rows for k in keys if not math.isfinite(r[k])]
    assert not bad, f'non-finite estimates: {bad[:3]}'


def _worst_drum_error(rows, reference, settle_s=0.0):
    """Return the largest drum difference (K) to ``reference`` from ``settle_s`` on."""
    assert len(rows) == len(reference)
    t0 = reference[0]['time_s']
    return max(abs(a - b) for x, y, r in zip(_drums(rows), _drums(reference), reference)
               if r['time_s'] - t0 >= settle_s for a, b in zip(x, y))


def test_one_0_kpa_pressure_frame_replays_to_the_end(ok_log, fault_free, tmp_path):
    # The issue's recipe: today "parameter 'air_density': impossible ambient 0.0 deg C,
    # 0.0 kPa", exit 1, no output.
    bad = tmp_path / 'p.log'
    with open(bad, 'w') as f:
        subprocess.run(['sed', r'0,/ 18FEF5\(..\)#../s// 18FEF5\1#00/', str(ok_log)],
                       stdout=f, check=True)
    csv = tmp_path / 'p.csv'
    r = _cli('replay', str(bad), '--csv', str(csv))
    # completed, with a data problem: exit status 3 and the drop named on stderr
    assert r.returncode == EXIT_DATA_PROBLEMS, r.stderr
    assert '1 implausible values dropped' in r.stderr
    assert 'implausible values dropped: 1 (barometric_pressure_pa 1)' in r.stdout
    assert 'Traceback' not in r.stderr
    _, _, rows = _replay(bad)
    _assert_finite(rows)
    # one AMB pressure missing for a second: the road default's density, no visible change
    assert _worst_drum_error(rows, fault_free[2]) < 0.01


@pytest.mark.parametrize('case', [
    # (CAN id, edits, first s, end s, frames, dropped signal, drum bound K, from s)
    # 1,735 deg C (the largest AMB value, 0xFAFF) in the first AMB frame: drums started there
    # (dropped, the drums start at the next AMB frame 1 s later: compared from 5 s on)
    ('18FEF500', [_set_signal(0xFEF5, 0, 'ambient_air_temperature', 1734.96875)],
     0.0, math.inf, 1, 'ambient_temperature_c', 0.5, 5.0),
    # combination weight 10 kg and 642 t (SPN 1760 at 10 kg and its largest value) in every CVW
    ('18FE700B', [_set_signal(0xFE70, 0x0B, 'gross_combination_vehicle_weight', 10.0)],
     0.0, math.inf, None, 'gross_combination_weight_kg', 0.5, 0.0),
    ('18FE700B', [_set_signal(0xFE70, 0x0B, 'gross_combination_vehicle_weight', 642550.0)],
     0.0, math.inf, None, 'gross_combination_weight_kg', 0.5, 0.0),
], ids=['ambient_1735C', 'mass_10kg', 'mass_642t'])
def test_implausible_values_are_dropped_and_counted(ok_log, fault_free, tmp_path, case):
    can_id, edits, t_from, t_to, count, signal, bound, settle_s = case
    bad = tmp_path / 'bad.log'
    n = _damage(ok_log, bad, can_id, edits, t_from, t_to, count)
    summary, pipeline, rows = _replay(bad)
    _assert_finite(rows)
    assert len(rows) == len(fault_free[2])
    assert _worst_drum_error(rows, fault_free[2], settle_s) < bound
    assert pipeline.estimator.plausibility.dropped == {signal: n}
    lines = format_summary(summary, pipeline, rows)
    assert f'implausible values dropped: {n} ({signal} {n})' in lines


def test_an_open_thermocouple_is_as_if_not_sent(ok_log, tmp_path):
    # -273 deg C (raw 0) on the steer drum's thermocouple from the start: today the filter
    # takes a third of the readings (steer 13 K too cold after 60 s). Dropped, the estimate
    # is the one without that thermocouple (its value "not available", 0xFFFF).
    bad, missing = tmp_path / 'open.log', tmp_path / 'na.log'
    n = _damage(ok_log, bad, '18FF1080', [lambda p: _set_bits(p, 0, 16, 0)])
    _damage(ok_log, missing, '18FF1080', [lambda p: _set_bits(p, 0, 16, 0xFFFF)])
    _, pipeline, rows = _replay(bad)
    _assert_finite(rows)
    assert _worst_drum_error(rows, _replay(missing)[2]) == 0.0
    assert pipeline.estimator.plausibility.dropped == {'drum_temperature_c.steer': n}


def test_a_wheel_speed_of_251_kmh_for_10_s_adds_no_distance(ok_log, fault_free, tmp_path):
    # CCVS1 (both senders) at 250.996 km/h from 30 s to 40 s: today 585 m of phantom distance.
    bad = tmp_path / 'v.log'
    edit = [_set_signal(0xFEF1, 0, 'wheel_based_vehicle_speed', 250.99)]
    n = _damage(ok_log, bad, '18FEF100', edit, 30.0, 40.0)
    _damage(bad, bad, '18FEF121', edit, 30.0, 40.0)
    _, pipeline, rows = _replay(bad)
    _assert_finite(rows)
    ok_rows = fault_free[2]
    # the speed held over the 10 s (~11 m/s) instead of 70 m/s: within 20 m at the end
    assert abs(rows[-1]['distance_m'] - ok_rows[-1]['distance_m']) < 20.0
    assert abs(max(_drums(rows)[-1]) - max(_drums(ok_rows)[-1])) < 1.0
    assert len(rows) == len(ok_rows) - n  # those steps are missing, not invented
    assert pipeline.estimator.plausibility.dropped == {'wheel_speed_mps': n}


def test_brake_switches_stuck_off_follow_the_energy_balance(ok_log, fault_free, tmp_path):
    # CCVS1 brake switch, EBC1 EBS brake switch and EBC5 foundation brake use all say "off"
    # during a braked descent: today the drums get no service-brake heat at all.
    bad = tmp_path / 'off.log'
    _damage(ok_log, bad, '18FEF100', [_set_signal(0xFEF1, 0, 'brake_switch', 0.0)])
    _damage(bad, bad, '18F0010B', [_set_signal(0xF001, 0x0B, 'ebs_brake_switch', 0.0)])
    _damage(bad, bad, '18FDC40B', [_set_signal(0xFDC4, 0x0B, 'foundation_brake_use', 0.0)])
    summary, pipeline, rows = _replay(bad)
    _assert_finite(rows)
    assert all(r['braking'] == 0 for r in rows)
    # the heat the switches hid is in the estimate: within 3 K of the fault-free run (with
    # thermocouples; 10 K without them over the whole steep_short descent)
    # (after 20 s: the warm prior of the first steps, +-40 K, issue 9, is pulled onto the
    # lagged thermocouples, drum.thermocouple_lag_s 4 s, at rates that differ with the heat)
    assert _worst_drum_error(rows, fault_free[2], settle_s=20.0) < 3.0
    est = pipeline.estimator
    assert est.counters['brake_switch_disagreements'] == 1
    assert est.brake_switch_distrusted
    assert any(line.startswith('brake switches disagreed with the energy balance 1 times')
               for line in format_summary(summary, pipeline, rows))


def test_switches_that_work_are_not_distrusted(fault_free):
    est = fault_free[1].estimator
    assert est.counters['brake_switch_disagreements'] == 0
    assert est.counters['implausible'] == 0
    assert est.plausibility.dropped == {}


def test_diagnostics_warn_with_the_counts(ok_log, tmp_path):
    bad = tmp_path / 'm.log'
    n = _damage(ok_log, bad, '18FE700B',
                [_set_signal(0xFE70, 0x0B, 'gross_combination_vehicle_weight', 10.0)])
    est = _replay(bad)[1].estimator
    st = estimator_status(est.last_estimate, est.counters, est.drum.counters, 0, 0.1, 2.0)
    assert st.level == Level.WARN
    assert st.message == f'implausible values dropped: gross_combination_weight_kg {n}'
    assert st.values['implausible_dropped'] == n
    assert st.values['implausible_gross_combination_weight_kg'] == n
    assert st.values['brake_switch_disagreements'] == 0


# --- the table itself ---------------------------------------------------------------------

@pytest.fixture(scope='module')
def params():
    return load_parameters().for_node('estimator')


def test_non_finite_and_out_of_range_values_never_reach_the_filters(config, params):
    est = Estimator(config, params)
    for i, (name, value) in enumerate([('current_gear', math.inf), ('ambient_temperature_c',
                                       math.nan), ('barometric_pressure_pa', 0.0),
                                       ('drum_temperature_c.drive', -273.0),
                                       ('proprietary_signal', math.inf)]):
        assert est.update(Measurement(0.1 * i, name, value, 0)) == []
    assert est.counters['implausible'] == 5
    assert est.plausibility.dropped == {'current_gear': 1, 'ambient_temperature_c': 1,
                                        'barometric_pressure_pa': 1,
                                        'drum_temperature_c.drive': 1, 'proprietary_signal': 1}
    assert est.counters['measurements'] == 0


def test_rate_limit_drops_a_speed_jump_until_it_becomes_possible(params):
    p = Plausibility(PlausibilityLimits.from_params(params, 49000.0))
    assert p.accept(0.0, 'wheel_speed_mps', 10.0)
    assert p.accept(0.1, 'wheel_speed_mps', 10.4)  # 4 m/s^2
    assert not p.accept(0.2, 'wheel_speed_mps', 12.0)  # 16 m/s^2
    assert p.accept(0.3, 'wheel_speed_mps', 10.6)
    assert p.accept(10.3, 'wheel_speed_mps', 40.0)  # after a 10 s gap: 2.9 m/s^2
    assert p.dropped == {'wheel_speed_mps': 1}


def test_the_mass_limit_follows_the_configured_vehicle(params):
    p = Plausibility(PlausibilityLimits.from_params(params, 40000.0))
    assert p.accept(0.0, 'gross_combination_weight_kg', 60000.0)
    assert not p.accept(1.0, 'gross_combination_weight_kg', 60010.0)  # > 1.5 x 40 t
    assert not p.accept(2.0, 'gross_combination_weight_kg', 2990.0)  # < 3 t


@pytest.mark.parametrize('name, value, problem', [
    ('plausibility.ambient_temperature_c', [60.0, -50.0, 0.0], 'is not below maximum'),
    ('plausibility.drum_temperature_c', [-50.0, 900.0, -1.0], 'max_rate -1 is negative'),
    ('plausibility.gross_combination_weight_kg', [80000.0, 1e6, 0.0], 'mass_max_factor'),
])
def test_a_bad_row_is_one_config_error_naming_it(params, name, value, problem):
    with pytest.raises(ConfigError, match=problem) as info:
        PlausibilityLimits.from_params({**params, name: value}, 49000.0)
    assert info.value.parameter == name
    assert '\n' not in str(info.value)


def test_the_estimator_never_passes_an_impossible_ambient_to_air_density(config, params):
    # Whatever the table lets through (here: everything), air_density gets no 0 kPa / 0 K.
    wide = {**params, 'plausibility.barometric_pressure_pa': [-1e6, 1e6, 0.0],
            'plausibility.ambient_temperature_c': [-1e6, 1e6, 0.0]}
    est = Estimator(config, wide)
    road = dataclasses.replace(config.road)
    assert est._air_density(-300.0, 0.0) == est._air_density(road.ambient_temperature_c,
                                                             road.ambient_pressure_kpa * 1000.0)


def test_with_the_table_wide_open_no_bus_value_raises(config, params):
    # The table is configurable; the estimator must still never pass a bus value that raises
    # into physics (air_density, check_grade, gear_ratio, mass) whatever it lets through.
    from helpers.descent_truth import road, simulate
    wide = {**params, **{name: [-1e12, 1e12, 0.0] for name in params
                         if name.startswith('plausibility.') and isinstance(params[name], list)}}
    truth = simulate(config, road((3000.0, -0.07)), duration_s=20.0)
    absurd = [('gross_combination_weight_kg', -5.0), ('barometric_pressure_pa', 0.0),
              ('ambient_temperature_c', -300.0), ('pitch_rad', 1.4), ('altitude_m', 1e11),
              ('current_gear', 99.0), ('gear_ratio', 1e9), ('engine_speed_rad_s', 1e9),
              ('gross_combination_weight_kg', 0.0), ('barometric_pressure_pa', -1.0)]
    measurements = list(truth.measurements)
    for i, (name, value) in enumerate(absurd):
        t = 2.0 + 1.5 * i + 0.001
        measurements.append(Measurement(t, name, value, 0))
    measurements.sort(key=lambda m: m.timestamp)
    estimates = Estimator(config, wide).update_all(measurements)
    assert len(estimates) == sum(m.name == 'wheel_speed_mps' for m in truth.measurements)
    assert all(math.isfinite(t) for e in estimates for t in e.drum_temperature_c)
