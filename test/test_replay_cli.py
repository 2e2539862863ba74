# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor replay``: CSV columns and units, MCAP read back independently, PNG; bad input.

The MCAP is read with the ``mcap`` + ``mcap_ros2`` packages (not rosbags, which wrote it), as
Foxglove or PlotJuggler would read it. Bad input runs the real command line in a subprocess:
one line on stderr, no traceback, a non-zero exit status.
"""

import csv
import math
import subprocess
import sys

from brake_monitor import cli
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages import estimate_messages as em
from brake_monitor.settings.model import load_config
from helpers.bag_replay_helpers import ROOT, steep_minute_bag, truncated_copy, \
    write_other_bag
import pytest

#: Column name endings that carry the unit (SI), and the dimensionless names.
UNIT_SUFFIXES = ('_s', '_m', '_mps', '_mps2', '_c', '_w', '_n', '_kg', '_rpm', '_rad_s',
                 '_nm')  # N m: engine_friction_torque_nm (issue 9)
DIMENSIONLESS = {'grade', 'grade_std', 'gear', 'braking', 'recommended_gear', 'truth_grade',
                 'truth_gear', 'gear_advice', 'max_safe_speed_gear', 'status_level',
                 'gearbox_disagrees',
                 # issue 9: source labels and the force-balance grade
                 'engine_brake_source', 'mass_source', 'grade_force_balance',
                 'grade_force_balance_std',
                 'drum_initial_state',  # issue 9: the drums' start (a label)
                 # issue 9: the service-brake force's source (a label), the lagged pedal
                 'service_brake_source', 'pedal_applied_fraction'}
BRAKE_MONITOR = [sys.executable, '-m', 'brake_monitor.cli']


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """One minute of the steep descent, background traffic included."""
    return steep_minute_bag(tmp_path_factory)


@pytest.fixture(scope='module')
def replayed(bag, tmp_path_factory):
    out = tmp_path_factory.mktemp('replay_out')
    paths = {'csv': out / 'replay.csv', 'mcap': out / 'replay.mcap', 'plot': out / 'replay.png'}
    status = cli.main(['replay', str(bag), '--csv', str(paths['csv']), '--out',
                       str(paths['mcap']), '--plot', str(paths['plot']), '--quiet'])
    assert status == 0
    return paths


def _rows(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_csv_one_row_per_step_si_units_in_names(replayed):
    header, rows = _rows(replayed['csv'])
    groups = load_config().drums.names
    required = ['time_s', 'distance_m', 'speed_mps', 'grade', 'grade_std']
    for g in groups:
        required += [f'drum_{g}_c', f'drum_{g}_std_c']
    assert header[:5] == required[:5]
    assert set(required) <= set(header)
    for name in header:
        assert name in DIMENSIONLESS or name.endswith(UNIT_SUFFIXES), name
    # the bag's truth and thermocouples ride along
    assert {'truth_speed_mps', 'truth_grade', 'truth_drum_drive_c'} <= set(header)
    assert any(h.startswith('thermocouple_drive') for h in header)

    col = {n: i for i, n in enumerate(header)}
    times = [float(r[col['time_s']]) for r in rows]
    assert times == sorted(times) and 550 <= len(rows) <= 610  # CCVS1 at 10 Hz for 60 s
    dist = [float(r[col['distance_m']]) for r in rows]
    assert all(b >= a for a, b in zip(dist, dist[1:]))
    speed = [float(r[col['speed_mps']]) for r in rows]
    assert 9.0 < sum(speed) / len(speed) < 14.0  # 40 km/h on steep_short
    # distance is the integral of speed (zero-order hold between the 10 Hz samples)
    integral = sum(v * (t1 - t0) for v, t0, t1 in zip(speed, times, times[1:]))
    assert dist[-1] == pytest.approx(integral, rel=1e-6)
    for g in groups:
        temps = [float(r[col[f'drum_{g}_c']]) for r in rows]
        stds = [float(r[col[f'drum_{g}_std_c']]) for r in rows]
        assert all(math.isfinite(t) for t in temps) and all(s > 0 for s in stds)
        # a minute of braking on 6-8 % (from the lowest: the first steps are the warm prior,
        # ambient + 15 K, until the thermocouples pull it onto the drums; issue 9)
        assert temps[-1] > min(temps) + 10.0


def test_mcap_read_back_by_mcap_ros2(replayed):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    header, rows = _rows(replayed['csv'])
    counts, types, mismatched = {}, {}, 0
    with open(replayed['mcap'], 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for ch in summary.channels.values():
            types[ch.topic] = summary.schemas[ch.schema_id].name
            assert ch.message_encoding == 'cdr'
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            header = getattr(decoded, 'header', None)
            if channel.topic.startswith(('/truth/', '/test_rig/')):
                continue  # the source bag's reference topics, copied as recorded
            if header is None:  # std_msgs/UInt8 gear and the /signals/* Float64: no header
                assert channel.topic == '/' + em.GEAR_TOPIC or \
                    channel.topic.startswith('/signals/'), channel.topic
                continue
            stamp = header.stamp
            if stamp.sec * 1_000_000_000 + stamp.nanosec != message.log_time:
                mismatched += 1
    assert mismatched == 0  # log time = header stamp = the measurement's receive time
    groups = load_config().drums.names
    expected = {'vehicle/velocity': 'geometry_msgs/msg/TwistStamped',
                'vehicle/fix': 'sensor_msgs/msg/NavSatFix',
                'vehicle/engine': 'sensor_msgs/msg/JointState',
                'vehicle/gear': 'sensor_msgs/msg/Joy'}
    expected.update({conversions.DRUM_TOPIC_PREFIX + g: 'sensor_msgs/msg/Temperature'
                     for g in groups})
    # the estimator's and the advisor's topics, with the nodes' message types
    for topic, kind in {**em.estimate_topics(groups), **em.advice_topics(groups)}.items():
        expected[topic] = f'{kind.__module__.split(".")[0]}/msg/{kind.__name__}'
        assert counts['/' + topic] == len(rows), topic  # one of each per output step
    for topic, msgtype in expected.items():
        assert types.get('/' + topic) == msgtype, topic  # absolute, as ros2 bag record
    # every type is a standard (common_interfaces) one
    assert all(t.split('/')[0] in ('geometry_msgs', 'sensor_msgs', 'std_msgs', 'nav_msgs',
                                   'diagnostic_msgs') for t in types.values()), types
    assert counts['/vehicle/velocity'] == len(rows)  # one CCVS1 speed per step


def test_plot_is_a_png_with_content(replayed):
    import matplotlib.image as mpimg
    data = replayed['plot'].read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    img = mpimg.imread(replayed['plot'])
    assert img.shape[0] > 600 and img.shape[1] > 800
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_summary_names_outputs_and_speed(bag, tmp_path):
    proc = subprocess.run(BRAKE_MONITOR + ['replay', str(bag), '--csv', str(tmp_path / 'a.csv')],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert 'x real time' in proc.stdout and 'final drum temperatures' in proc.stdout
    assert str(tmp_path / 'a.csv') in proc.stdout
    assert proc.stderr == ''  # no progress bar when stderr is not a terminal


def _bad_inputs(bag, tmp):
    bad_profile = tmp / 'bad_profile.csv'
    bad_profile.write_text('chainage_m,elevation_m\n0.0,1000.0\n100.0,not-a-number\n')
    return {
        'bag without the CAN topic': (
            ['replay', str(write_other_bag(tmp / 'thermo', 'test_rig/drum_temperature/d1',
                                           'sensor_msgs/msg/Temperature'))],
            "no topic 'from_can_bus'"),
        'CAN topic of the wrong type': (
            ['replay', str(write_other_bag(tmp / 'text', 'from_can_bus',
                                           'std_msgs/msg/String'))],
            'std_msgs/msg/String'),
        'unreadable profile CSV': (
            ['simulate', '--profile', str(bad_profile), '--out', str(tmp / 'never')],
            'bad_profile.csv'),
        'missing bag': (['replay', str(tmp / 'nowhere')], 'nowhere'),
        'bag without frames': (['replay', str(_empty_bag(tmp / 'empty'))], 'no CAN frames'),
    }


def _empty_bag(path):
    from brake_monitor.sources.bag import BagFrameWriter
    BagFrameWriter(path).close()  # the from_can_bus topic, no message on it
    return path


@pytest.mark.parametrize('case', ['bag without the CAN topic',
                                  'CAN topic of the wrong type', 'unreadable profile CSV',
                                  'missing bag', 'bag without frames'])
def test_bad_input_one_line_non_zero_exit(case, bag, tmp_path):
    args, needle = _bad_inputs(bag, tmp_path)[case]
    csv_out = tmp_path / 'partial.csv'
    extra = ['--csv', str(csv_out)] if args[0] == 'replay' else []
    proc = subprocess.run(BRAKE_MONITOR + args + extra, capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert 'Traceback' not in proc.stderr and needle in lines[0]
    assert lines[0].startswith(f'brake-monitor {args[0]}: error: ')
    assert not csv_out.exists()  # no half-written output


def test_truncated_bag_replays_up_to_the_damage(bag, tmp_path):
    """A bag cut short (a recorder that lost power): exit 3, warnings naming it on stderr."""
    cut = truncated_copy(bag, tmp_path / 'cut')
    proc = subprocess.run(BRAKE_MONITOR + ['replay', str(cut), '--csv', str(tmp_path / 'c.csv')],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 3, proc.stderr  # completed with data problems
    lines = proc.stderr.strip().splitlines()
    assert all(ln.startswith('brake-monitor replay: warning: ') for ln in lines)
    assert any(ln.startswith(f'brake-monitor replay: warning: {cut}: ') for ln in lines)
    assert 'damaged input: ' in proc.stdout and (tmp_path / 'c.csv').exists()


def test_main_job_replays_the_bundled_bag(tmp_path):
    """``brake-monitor run`` (what scripts/run_main.sh runs): bundled bag -> CSV, plot, summary."""
    proc = subprocess.run(BRAKE_MONITOR + ['run', '--output-dir', str(tmp_path / 'out')],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (ROOT / 'bags' / 'steep_short').resolve().as_posix() in proc.stdout
    header, rows = _rows(tmp_path / 'out' / 'replay.csv')
    assert 3500 < len(rows) < 3700  # 362 s of CCVS1 at 10 Hz (bags/README.md)
    assert 'truth_drum_steer_c' in header
    assert (tmp_path / 'out' / 'replay.png').read_bytes()[:4] == b'\x89PNG'
    for needle in ('x real time', 'final drum temperatures', 'within +- 2 sigma',
                   'shortest safe distance'):
        assert needle in proc.stdout, needle
