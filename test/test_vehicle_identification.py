# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Vehicle Identification (VI, PGN 65260 / SPN 237): the VIN from the bus, into replay and fleet.

The BAM sequences are written out byte by byte per SAE J1939-21 (5.10.3.5 TP.CM_BAM: control
byte 32, total message size LSB/MSB, number of packets, 0xFF, PGN of the packeted message LSB
first; 5.10.4 TP.DT: sequence number 1..N, 7 data bytes, unused bytes of the last packet 0xFF;
TP.CM = PGN 60416 = 0xEC00, TP.DT = PGN 60160 = 0xEB00, priority 7, to the global address 255),
and SPN 237 per SAE J1939-71 (VIN, ASCII, variable length, delimiter '*').
"""

from pathlib import Path

from brake_monitor import cli
from brake_monitor.commands.replay import format_summary, replay_to_outputs
from brake_monitor.fleet.discovery import drive_of
from brake_monitor.fleet.drive import apply_vin, replay_drive
from brake_monitor.fleet.mapping import load_mapping
from brake_monitor.fleet.table import read_rows
from brake_monitor.frames import CanFrame, FrameArrays
from brake_monitor.j1939.identification import decode_vin, vi_frames, vi_payload
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.j1939.signals import PGN_VI
from helpers.bag_replay_helpers import simulate_bag
import pytest

VIN = '1FUJGLDR5CLBP8834'  # 17 characters, ISO 3779 form (no I, O, Q)
CM_ID = 0x1CECFF00  # priority 7, PGN 0xEC00 (TP.CM), DA 255, SA 0 (engine)
DT_ID = 0x1CEBFF00  # priority 7, PGN 0xEB00 (TP.DT), DA 255, SA 0


def _bam(payload, sa=0x00, t0=100.0, dt=0.05, skip=(), cut=None):
    """Return the frames of one BAM of PGN 65260 built by hand (J1939-21, module docstring)."""
    packets = (len(payload) + 6) // 7
    cm = bytes([32, len(payload) & 0xFF, len(payload) >> 8, packets, 0xFF,
                0xEC, 0xFE, 0x00])  # PGN 65260 = 0x00FEEC, LSB first
    frames = [CanFrame(t0, CM_ID & ~0xFF | sa, True, cm, 8)]
    for seq in range(1, packets + 1):
        if seq in skip or (cut is not None and seq > cut):
            continue
        chunk = payload[7 * (seq - 1):7 * seq]
        data = bytes([seq]) + chunk + b'\xff' * (7 - len(chunk))
        frames.append(CanFrame(t0 + seq * dt, DT_ID & ~0xFF | sa, True, data, 8))
    return frames


def _ingest(frames, arrays=False):
    ingest = J1939Ingest()
    if arrays:
        ingest.feed_arrays(FrameArrays.from_frames(frames))
    else:
        for f in frames:
            ingest.feed(f)
    ingest.finish()
    return ingest


def test_vi_frames_are_the_j1939_21_bam_sequence():
    frames = vi_frames(VIN, 0x00, timestamp=100.0)
    assert frames == _bam(VIN.encode() + b'*')
    # 18 bytes (17 + '*') -> 3 packets; the announce and the last packet spelled out
    assert frames[0].data == bytes.fromhex('20 12 00 03 ff ec fe 00')
    assert frames[3].data == b'\x03834*\xff\xff\xff'
    assert PGN_VI == 65260


@pytest.mark.parametrize('arrays', [False, True], ids=['feed', 'feed_arrays'])
@pytest.mark.parametrize('payload', [VIN.encode() + b'*', VIN.encode(),
                                     VIN.encode() + b'*\xff\xff', VIN.encode() + b'\x00\x00'],
                         ids=['with-star', 'without-star', 'star-padding', 'nul-padding'])
def test_a_vin_with_and_without_the_trailing_star(payload, arrays):
    ingest = _ingest(_bam(payload), arrays)
    vi = ingest.identification
    assert vi.vin == VIN and vi.vins == {0: VIN}
    assert (vi.messages, vi.invalid, vi.failed_transfers) == (1, 0, 0)
    assert ingest.stats.unknown_pgn == 0  # TP frames are no unknown PGN


def test_decode_vin_rules():
    assert decode_vin(b'ABC*DEF*') == 'ABC'  # the first field
    assert decode_vin(b'*') is None and decode_vin(b'\xff' * 9) is None
    assert decode_vin(b'1FUJ\x01GLDR5*') is None  # control character: not a VIN
    assert decode_vin('1FUJGLDR5CLBP883Ä*'.encode('latin-1')) is None  # not ASCII
    with pytest.raises(ValueError, match='printable ASCII'):
        vi_payload('AB*C')


@pytest.mark.parametrize('arrays', [False, True], ids=['feed', 'feed_arrays'])
def test_corrupt_and_partial_transfers_are_ignored_and_counted(arrays):
    payload = VIN.encode() + b'*'
    frames = (_bam(payload, t0=10.0, skip=(2,))            # a lost packet: sequence error
              + _bam(payload, t0=20.0, dt=0.9)             # packets 900 ms apart: T1 timeout
              + _bam(b'\x01\x02\x03\x04\x05\x06\x07\x08\x09*', t0=30.0)  # complete, not text
              + _bam(payload, t0=40.0, cut=2))             # recording ends mid-transfer
    ingest = _ingest(frames, arrays)
    vi = ingest.identification
    assert vi.vin == '' and vi.vins == {}
    assert vi.failed_transfers == 3 and vi.invalid == 1 and vi.messages == 1
    assert 'no valid VIN' in vi.summary_line() and '3 transfer(s) lost' in vi.summary_line()
    # the same stream with one good VI at the end: the VIN is there, the failures still counted
    ingest = _ingest(frames[:-3] + _bam(payload, t0=50.0, sa=0x17), arrays)
    assert ingest.identification.vins == {0x17: VIN}
    assert ingest.identification.failed_transfers == 2


def test_two_sources_disagree_the_most_sent_vin_wins():
    other = 'WDB9634031L123456'
    frames = (_bam(other.encode() + b'*', sa=0x21, t0=1.0) + _bam(VIN.encode() + b'*', t0=2.0)
              + _bam(VIN.encode() + b'*', t0=3.0))
    vi = _ingest(frames).identification
    assert vi.vin == VIN and vi.vins == {0x00: VIN, 0x21: other}
    assert vi.summary_line() == (f'vehicle identification (PGN 65260): VIN {VIN} from SA 0x00 '
                                 f'(3 message(s), other VIN(s) {other})')


def test_apply_vin_order_rule_then_vin_then_path():
    row = {'truck_id': 'truck_a', 'vin': VIN}
    apply_vin(row, truck_from_rule=False)
    assert row['truck_id'] == VIN and row['truck_id_from'] == 'vin'
    row = {'truck_id': 'B-40t', 'vin': VIN}
    apply_vin(row, truck_from_rule=True)
    assert row['truck_id'] == 'B-40t' and row['truck_id_from'] == 'rule'
    row = {'truck_id': 'truck_a', 'vin': ''}
    apply_vin(row, truck_from_rule=False)
    assert row['truck_id'] == 'truck_a' and row['truck_id_from'] == 'path'


@pytest.fixture(scope='module')
def vin_drives(tmp_path_factory):
    """Two 40 s drives of one seed: with the VIN on the bus (simulate --vin) and without."""
    root = tmp_path_factory.mktemp('vin')
    (root / 'fleet' / 'truck_c').mkdir(parents=True)
    with_vin = simulate_bag(root / 'fleet' / 'truck_c' / 'with_vin', '--seed', '6',
                            '--duration', '40', '--vin', VIN)
    without = simulate_bag(root / 'without', '--seed', '6', '--duration', '40')
    return root, with_vin, without


def test_simulated_vin_reaches_the_replay_summary_and_changes_nothing_else(vin_drives):
    _, with_vin, without = vin_drives
    summary, pipeline, rows = replay_to_outputs(with_vin, keep_rows=True)
    assert summary.vin == VIN
    lines = format_summary(summary, pipeline, rows)
    assert f'vehicle identification (PGN 65260): VIN {VIN} from SA 0x00 (1 message(s))' in lines
    plain, plain_pipeline, plain_rows = replay_to_outputs(without, keep_rows=True)
    assert plain.vin == '' and not any('vehicle identification' in x
                                       for x in format_summary(plain, plain_pipeline))
    assert summary.frames == plain.frames + 4  # TP.CM + 3 TP.DT, sent once at start
    assert rows == plain_rows  # the VI frames carry no measurement


def test_fleet_row_with_the_vin(vin_drives, tmp_path):
    root, with_vin, without = vin_drives
    row = replay_drive(drive_of(with_vin), truck='truck_c')
    assert row['status'] == 'ok' and row['vin'] == VIN and row['truck_id'] == VIN
    assert row['truck_id_from'] == 'vin' and row['vin_source_address'] == 0
    assert (row['vi_messages'], row['vi_invalid'], row['vi_failed_transfers']) == (1, 0, 0)
    row = replay_drive(drive_of(with_vin), truck='C', truck_from_rule=True)
    assert row['truck_id'] == 'C' and row['vin'] == VIN and row['truck_id_from'] == 'rule'
    row = replay_drive(drive_of(without), truck='x')
    assert row['vin'] == '' and row['truck_id'] == 'x' and row['vin_source_address'] == -1
    mapping_file = tmp_path / 'trucks.yaml'
    mapping_file.write_text("trucks:\n  - match: '*/other/*'\n    truck: O\n")
    mapping = load_mapping(mapping_file)
    assert mapping.rule_truck('/a/other/b') == 'O' and mapping.rule_truck(str(with_vin)) is None


@pytest.mark.slow
def test_fleet_command_takes_the_vin_unless_a_rule_names_the_truck(vin_drives, tmp_path,
                                                                   capsys):
    root, with_vin, without = vin_drives
    out = tmp_path / 'out'
    status = cli.main(['fleet', str(with_vin), str(without), '--out', str(out), '--workers', '1',
                       '--progress', 'never'])
    assert status == 0, capsys.readouterr()
    rows = {Path(r['source_path']).name: r for r in read_rows(out / 'drives.parquet')}
    assert rows['with_vin']['truck_id'] == VIN and rows['with_vin']['vin'] == VIN
    assert rows['without']['truck_id'] == root.name and rows['without']['vin'] == ''
    header = (out / 'drives.csv').read_text().splitlines()[0]
    assert header.startswith('"source_path","truck_id","vin",')
    (tmp_path / 'trucks.yaml').write_text("trucks:\n  - match: '*/truck_c/*'\n    truck: C\n")
    out2 = tmp_path / 'out2'
    status = cli.main(['fleet', str(with_vin), '--out', str(out2), '--workers', '1',
                       '--mapping', str(tmp_path / 'trucks.yaml'), '--progress', 'never'])
    assert status == 0
    (row,) = read_rows(out2 / 'drives.parquet')
    assert row['truck_id'] == 'C' and row['vin'] == VIN
