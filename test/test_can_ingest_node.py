# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The real can_ingest node over DDS, fed from a real candump log and a real MCAP bag.

The node runs as its own process (``python -m brake_monitor.nodes.can_ingest_node``); an
rclpy recorder in this process subscribes before the replay starts
(``replay.wait_for_subscribers``)
and checks values (SI, against the scenario's known inputs), stamps (= frame receive times),
/clock and /diagnostics.
"""

import math
import subprocess

from brake_monitor.errors import ConfigError, InputError
from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.nodes import can_ingest_node
from brake_monitor.nodes.diagnostics import status_values
from brake_monitor.ros_messages import conversions as cv
from helpers.can_ingest_helpers import expected_si, INPUT, node_command, wheel_speed_kmh, \
    write_bag, write_log
from helpers.node_graph import run_can_ingest, watch_can_ingest
import pytest

pytestmark = pytest.mark.ros  # the node runs as its own process

ROS = ('-p', 'replay.exit_at_end:=true', '-p', 'use_sim_time:=true',
       '-p', 'replay.start_delay_s:=20.0', '-p', 'replay.wait_for_subscribers:=1')


def _replay(source_args):
    return run_can_ingest(*source_args, *ROS)


def _stamp(msg):
    return cv.from_stamp(msg.header.stamp)


def _check_run(messages, frames, time_resolution):
    exp = expected_si()
    frame_times = sorted({f.timestamp for f in frames})

    def is_frame_time(t):
        return any(abs(t - ft) <= time_resolution for ft in frame_times)

    # every message is stamped with the receive time of a frame, never with now()
    for topic, msgs in messages.items():
        if topic.startswith('vehicle/') or topic == 'sensor_data_qos':
            assert msgs, topic
            assert all(is_frame_time(_stamp(m)) for m in msgs), topic

    # vehicle/velocity: one message per CCVS1 frame, SPN 84 in m/s, stamped with that frame
    ccvs = [f.timestamp for f in frames if (f.arbitration_id >> 8) & 0x3FFFF == 0xFEF1]
    vel = messages['vehicle/velocity']
    assert len(vel) == len(ccvs)  # reliable QoS: none lost
    for i, (msg, t) in enumerate(zip(vel, ccvs)):
        assert msg.twist.linear.x == pytest.approx(wheel_speed_kmh(i) / 3.6, abs=1 / 256 / 3.6)
        assert _stamp(msg) == pytest.approx(t, abs=time_resolution)
        assert msg.header.frame_id == 'base_link'
    assert len(messages['sensor_data_qos']) > 0  # a qos_profile_sensor_data consumer matches

    engine = [m for m in messages['vehicle/engine'] if not math.isnan(m.velocity[0])]
    assert engine[0].velocity[0] == pytest.approx(exp['engine_speed_rad_s'], abs=0.125 * 0.11)
    assert engine[0].effort[0] == pytest.approx(exp['engine_torque_nm'])  # SPN 513 x 544
    retarder = messages['vehicle/retarder'][-1]
    assert retarder.effort[0] == pytest.approx(exp['retarder_torque_nm'])  # SPN 520 x 556
    gear = [m for m in messages['vehicle/gear'] if not math.isnan(m.axes[0])][0]
    assert list(gear.axes) == pytest.approx([INPUT['current_gear'], INPUT['selected_gear'],
                                             INPUT['gear_ratio']], abs=1e-3)
    fix = messages['vehicle/fix'][-1]
    assert fix.latitude == pytest.approx(INPUT['latitude_deg'], abs=1e-7)
    assert fix.longitude == pytest.approx(INPUT['longitude_deg'], abs=1e-7)
    assert fix.altitude == pytest.approx(INPUT['altitude_m'], abs=0.125)
    assert fix.header.frame_id == 'gnss'
    att = messages['vehicle/attitude'][-1]
    assert att.vector.y == pytest.approx(-exp['pitch_rad'], abs=math.radians(1 / 128))
    assert messages['vehicle/barometric_pressure'][-1].fluid_pressure == exp['pressure_pa']
    assert messages['vehicle/ambient_temperature'][-1].temperature == INPUT['ambient_c']
    assert messages['vehicle/mass/combination'][-1].inertia.m == INPUT['gcw_kg']
    assert messages['vehicle/odometer'][-1].position[0] == INPUT['distance_m']
    for name, value in zip(('steer', 'drive', 'trailer'), INPUT['drum_c']):
        assert messages[f'vehicle/drum_temperature/{name}'][-1].temperature == value

    # the inverse gives back what the decoder produced from the same frames (estimator path)
    decoded = J1939Ingest(load_j1939_config()).feed_all(frames)
    back = {}
    for topic, msgs in messages.items():
        if topic.startswith('vehicle/'):
            for msg in msgs:
                for m in cv.measurements_from_msg(topic, msg):
                    back.setdefault(m.name, []).append(m)
    for m in decoded:
        got = [b for b in back[m.name] if abs(b.timestamp - m.timestamp) <= time_resolution]
        assert got, (m.name, m.timestamp)
        assert any(b.value == pytest.approx(m.value, rel=1e-6, abs=1e-9) for b in got), m

    # /clock: frame times, in order, over the whole recording
    clock = [cv.from_stamp(c.clock) for c in messages['/clock']]
    assert clock == sorted(clock)
    assert clock[0] == pytest.approx(frame_times[0], abs=time_resolution)
    assert clock[-1] >= frame_times[-1] - 0.011

    # /diagnostics on the node clock (sim time = frame times), source and signal statuses
    diag = messages['/diagnostics']
    assert all(frame_times[0] - 1e-3 <= _stamp(d) <= frame_times[-1] + 1e-3 for d in diag)
    last = {s.name: s for s in diag[-1].status}
    source = last['can_ingest: source']
    values = status_values(source)
    assert source.hardware_id
    assert int(values['frames']) == len(frames)
    assert int(values['malformed_frames']) >= 1  # the truncated EEC1
    assert int(values['error_frames']) == 1
    assert source.message == 'end of file'
    assert last['can_ingest: signal wheel_speed_mps'].level == b'\x00'  # fresh
    stale = last['can_ingest: signal tacho_speed_mps']  # TCO1 is not in the recording
    assert stale.level == b'\x03' and status_values(stale)['values'] == '0'


def test_log_file_replay(tmp_path):
    log = tmp_path / 'drive.log'
    frames = write_log(log)
    messages, _ = _replay(['-p', 'source.type:=log', '-p', f'source.log_path:={log}'])
    _check_run(messages, frames, time_resolution=1e-6)  # candump -l: microseconds


def test_bag_replay_as_fast_as_possible(tmp_path):
    bag = tmp_path / 'drive_bag'
    frames = write_bag(bag)
    messages, _ = _replay(['-p', 'source.type:=bag', '-p', f'source.bag_path:={bag}',
                           '-p', 'replay.rate:=0.0'])
    # header stamps in ns; a double holds epoch seconds to ~0.24 us
    _check_run(messages, frames, time_resolution=5e-7)


@pytest.mark.parametrize('args, needle', [
    (['-p', 'replay.rate:=2'], "parameter 'replay.rate': expected a double, got 2; write 2.0"),
    (['-p', 'source.type:=log', '-p', 'source.log_path:=/nonexistent/drive.log'],
     '/nonexistent/drive.log: no such file'),
    (['-p', 'source.type:=bag'], "parameter 'source.bag_path': empty"),
])
def test_bad_parameter_exits_with_one_line(args, needle):
    proc = subprocess.run(node_command(*args), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert '[FATAL]' in lines[0] and needle in lines[0]
    assert 'Traceback' not in proc.stderr


def test_sources_open_through_open_frame_source(tmp_path):
    """Bag and log paths open the readers open_frame_source picks; a live bus is receive-only."""
    bag, log = tmp_path / 'drive_bag', tmp_path / 'drive.log'
    frames = write_bag(bag)
    write_log(log)
    reader = can_ingest_node._open_file('bag', str(bag), 'from_can_bus')
    assert type(reader).__name__ == 'BagFrameReader' and reader.topic == 'from_can_bus'
    assert len(list(reader)) == len(frames)
    reader = can_ingest_node._open_file('log', str(log), 'from_can_bus')
    assert type(reader).__name__ == 'LogFrameReader' and len(list(reader)) == len(frames)
    live = can_ingest_node._open_live({
        'source.interface': 'virtual', 'source.channel': 'bm_h4_open', 'source.bitrate': 250000,
        'source.reconnect_min_s': 0.2, 'source.reconnect_max_s': 0.1,
        'source.silence_reopen_s': 1.5})
    try:
        assert type(live).__name__ == 'LiveFrameSource' and live.listen_only
        assert live.reconnect_initial_s == live.reconnect_max_s == 0.2  # max <- min
        assert live.silence_reopen_s == 1.5
    finally:
        live.close()


@pytest.mark.parametrize('kind, name, needle', [
    ('bag', 'drive.log', "parameter 'source.bag_path': "),
    ('log', 'drive_bag', "parameter 'source.log_path': "),
])
def test_source_type_must_match_the_file(tmp_path, kind, name, needle):
    write_bag(tmp_path / 'drive_bag')
    write_log(tmp_path / 'drive.log')
    with pytest.raises(ConfigError, match=needle) as err:
        can_ingest_node._open_file(kind, str(tmp_path / name), 'from_can_bus')
    assert f'but source.type is {kind}' in str(err.value)


def test_missing_file_and_unknown_interface_are_one_line_errors(tmp_path):
    with pytest.raises(InputError, match='no such file or bag'):
        can_ingest_node._open_file('bag', str(tmp_path / 'nothing'), 'from_can_bus')
    with pytest.raises(ConfigError, match="parameter 'source.interface': unknown python-can"):
        can_ingest_node._open_live({'source.interface': 'nocan', 'source.channel': '',
                                    'source.bitrate': 250000, 'source.reconnect_min_s': 0.5,
                                    'source.reconnect_max_s': 30.0,
                                    'source.silence_reopen_s': 0.0})


def test_live_bus_that_cannot_be_opened_is_reported_and_retried():
    # A SocketCAN channel that does not exist (or no SocketCAN at all, as on this machine):
    # the node keeps running, reports the failure in /diagnostics and retries with back-off.
    messages = watch_can_ingest(
        lambda got: len(got.get('/diagnostics', [])) >= 8,
        '-p', 'source.type:=live', '-p', 'source.interface:=socketcan',
        '-p', 'source.channel:=bm_missing0', '-p', 'diagnostics.period_s:=0.2',
        '-p', 'source.reconnect_min_s:=0.1', '-p', 'source.reconnect_max_s:=0.4',
        message='no diagnostics from can_ingest')
    source = [s for a in messages['/diagnostics'] for s in a.status
              if s.name == 'can_ingest: source'][-1]
    values = status_values(source)
    assert source.level in (b'\x01', b'\x02')  # WARN while connecting, ERROR once lost
    assert source.hardware_id == 'socketcan:bm_missing0'
    assert values['bus_state'] in ('connecting', 'disconnected')
    assert values['connected'] == 'false' and values['last_error']
    assert values['frames'] == '0' and values['last_frame_age_s'] == 'nan'
    assert float(values['retry_in_s']) <= 0.4  # back-off capped by source.reconnect_max_s
    signals = [s for s in messages['/diagnostics'][-1].status
               if s.name.startswith('can_ingest: signal ')]
    assert signals and all(s.level == b'\x03' for s in signals)  # nothing received: STALE


def test_log_replay_drops_odd_stamps_as_brake_monitor_replay_does(tmp_path):
    # the node reads recorded sources through the same stamp checks (sources/stamps.py):
    # NaN / 1e300 stamped lines are dropped, the rest replays as from the clean log
    log = tmp_path / 'drive.log'
    frames = write_log(log)
    lines = log.read_text().splitlines()
    odd = [f'(nan){lines[3][lines[3].index(")") + 1:]}',
           f'(1e300){lines[5][lines[5].index(")") + 1:]}']
    log.write_text('\n'.join(lines[:10] + odd + lines[10:]) + '\n')
    messages, out = _replay(['-p', 'source.type:=log', '-p', f'source.log_path:={log}'])
    _check_run(messages, frames, time_resolution=1e-6)
    assert 'Traceback' not in out


def test_vin_of_the_bus_is_published_latched(tmp_path):
    """VI (PGN 65260, SPN 237) by BAM in the log: vehicle/vin carries it once (issue 9)."""
    from brake_monitor.j1939.identification import vi_frames
    from brake_monitor.nodes.publishing import VIN_TOPIC
    from brake_monitor.sources.logfile import write_candump
    from helpers.can_ingest_helpers import scenario_frames, T0
    vin = 'LZZ5BLSJ9JN123456'
    frames = sorted(scenario_frames() + vi_frames(vin, 0x00, timestamp=T0 + 0.5),
                    key=lambda f: f.timestamp)
    log = tmp_path / 'vin.log'
    write_candump(log, frames, channel='can0')
    messages, _ = _replay(['-p', 'source.type:=log', '-p', f'source.log_path:={log}'])
    assert [m.data for m in messages[VIN_TOPIC]] == [vin]
