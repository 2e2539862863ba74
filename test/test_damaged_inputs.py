# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 8 (d): frames that are not classic J1939, and damaged files.

Real files only: an MCAP written by ``brake-monitor simulate --out x.mcap`` (cut at several
points, bits flipped in a chunk, re-written with CRCs by the ``mcap`` library as ``ros2 bag
record`` writes them), sqlite3 bags of the simulator, candump logs of ``simulate --format
candump`` with CAN FD and 9-byte lines, garbage renamed to every suffix the readers take.
"""

import math
import struct
import subprocess
import sys
import tracemalloc

from brake_monitor import cli
from brake_monitor.errors import EXIT_DATA_PROBLEMS
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.sources import open_frame_source
from brake_monitor.sources.bag import BagFrameReader
from brake_monitor.sources.logfile import LogFrameReader, MAX_LINE
from helpers.bag_replay_helpers import bag_file, ROOT, simulate_bag
import pytest

BRAKE_MONITOR = [sys.executable, '-m', 'brake_monitor.cli']


@pytest.fixture(scope='module')
def mcap_file(tmp_path_factory):
    """Five minutes of the steep descent as one zstd MCAP file (about 2 MB, 6 chunks)."""
    return simulate_bag(tmp_path_factory.mktemp('damaged') / 'x.mcap', '--duration', '300')


@pytest.fixture(scope='module')
def full_frames(mcap_file):
    return list(BagFrameReader(mcap_file))


@pytest.fixture(scope='module')
def candump(tmp_path_factory):
    path = tmp_path_factory.mktemp('candump') / 'ok.log'
    assert cli.main(['simulate', '--format', 'candump', '--duration', '20', '--out', str(path),
                     '--quiet']) == 0
    return path


def records(path):
    """Return ``[(opcode, offset, length)]`` of the top-level records of an MCAP file."""
    data = path.read_bytes()
    out, off = [], 8
    while off + 9 <= len(data):
        op, size = struct.unpack_from('<BQ', data, off)
        out.append((op, off, size))
        if op == 0x02:  # footer
            break
        off += 9 + size
    return out


def chunks(path):
    return [(off, size) for op, off, size in records(path) if op == 0x06]


def cut_copy(src, dest, size):
    dest.write_bytes(src.read_bytes()[:size])
    return dest


def replay_cli(path, tmp_path):
    """Run ``brake-monitor replay PATH --csv`` as a process; return (proc, CSV rows)."""
    out = tmp_path / 'replay.csv'
    proc = subprocess.run(BRAKE_MONITOR + ['replay', str(path), '--csv', str(out)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    rows = out.read_text().splitlines() if out.exists() else []
    return proc, rows


def assert_finite_csv(rows):
    header = rows[0].split(',')
    for name in ('distance_m', 'speed_mps'):
        col = header.index(name)
        assert all(math.isfinite(float(r.split(',')[col])) for r in rows[1:]), name


# --- truncated MCAP: read up to the damage, with a warning naming where ---------------------

def cut_points(path):
    """Where a logger that lost power may have stopped writing: 1 MB, mid-chunk, mid-footer."""
    second = chunks(path)[1]
    return {'1 MB': 1_000_000, 'mid-chunk': second[0] + 9 + second[1] // 2,
            'mid-footer': path.stat().st_size - 12}


@pytest.mark.parametrize('where', ['1 MB', 'mid-chunk', 'mid-footer'])
def test_truncated_mcap_is_read_up_to_the_damage(mcap_file, full_frames, tmp_path, where):
    size = cut_points(mcap_file)[where]
    cut = cut_copy(mcap_file, tmp_path / 'cut.mcap', size)
    reader = BagFrameReader(cut)
    got = list(reader)
    assert got == full_frames[:len(got)]  # the same frames, in the same order, up to the cut
    if where == 'mid-footer':
        assert len(got) == len(full_frames)  # the data section is whole
    else:
        assert 0.2 * len(full_frames) < len(got) < len(full_frames)
        assert any(f'of {size:,}' in w and 'truncated' in w for w in reader.warnings)
    assert reader.warnings and all(w.startswith(str(cut)) and '\n' not in w
                                   for w in reader.warnings)
    assert f'{len(got)} frames' in reader.warnings[-1]
    arrays = BagFrameReader(cut)
    assert sum(len(a) for a in arrays.read_arrays()) == len(got)  # columns: the same frames
    assert arrays.warnings == reader.warnings


def test_truncated_mcap_replays_with_warnings_on_stderr(mcap_file, tmp_path):
    cut = cut_copy(mcap_file, tmp_path / 'cut.mcap', 1_000_000)
    proc, rows = replay_cli(cut, tmp_path)
    assert proc.returncode == EXIT_DATA_PROBLEMS, proc.stderr
    assert 'Traceback' not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert all(ln.startswith('brake-monitor replay: warning: ') for ln in lines)
    assert any(ln.startswith(f'brake-monitor replay: warning: {cut}: ') for ln in lines)
    assert 'damaged input: ' in proc.stdout
    assert len(rows) > 1000  # about 150 s of 300 at 10 Hz
    assert_finite_csv(rows)


# --- damaged chunks: skipped with a warning, the others read ---------------------------------

def flip_bits(src, dest, offset, n=4, step=997):
    data = bytearray(src.read_bytes())
    for k in range(n):
        data[offset + k * step] ^= 1 << k
    dest.write_bytes(bytes(data))
    return dest


def test_bit_flips_in_a_compressed_chunk_skip_that_chunk(mcap_file, full_frames, tmp_path):
    off, size = chunks(mcap_file)[1]
    flipped = flip_bits(mcap_file, tmp_path / 'flip.mcap', off + 9 + size // 3)
    reader = BagFrameReader(flipped)
    got = list(reader)
    assert any(f'chunk at byte {off:,} skipped' in w for w in reader.warnings)
    assert 0 < len(got) < len(full_frames)
    i = next(k for k, (a, b) in enumerate(zip(got, full_frames)) if a != b)
    assert i > 0 and got[:i] == full_frames[:i]  # the first chunk, whole
    assert got[i:] == full_frames[len(full_frames) - (len(got) - i):]  # the chunks after it
    proc, rows = replay_cli(flipped, tmp_path)
    assert proc.returncode == EXIT_DATA_PROBLEMS and 'Traceback' not in proc.stderr, \
        proc.stderr
    assert f'chunk at byte {off:,} skipped' in proc.stderr
    assert_finite_csv(rows)


def rewrite_with_crcs(src, dest):
    """Re-write an MCAP with the mcap library: uncompressed chunks, chunk and data CRCs."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    with open(src, 'rb') as f, open(dest, 'wb') as out:
        reader = make_reader(f)
        writer = Writer(out, chunk_size=256 * 1024, compression=CompressionType.NONE,
                        enable_crcs=True, enable_data_crcs=True)
        writer.start('ros2', 'test')
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id])
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time)
        writer.finish()
    return dest


def test_chunk_crc_mismatch_skips_the_chunk(mcap_file, full_frames, tmp_path):
    """Flips in uncompressed data only a CRC can see: without the check, values change."""
    crc = rewrite_with_crcs(mcap_file, tmp_path / 'crc.mcap')
    assert list(BagFrameReader(crc)) == full_frames  # intact: every CRC passes
    off, size = chunks(crc)[1]
    flipped = flip_bits(crc, tmp_path / 'crc_flip.mcap', off + 9 + size // 2, step=31)
    reader = BagFrameReader(flipped)
    got = list(reader)
    assert any(f'chunk at byte {off:,} skipped: chunk CRC mismatch' in w
               for w in reader.warnings)
    assert any('data-section CRC mismatch' in w for w in reader.warnings)
    assert 0 < len(got) < len(full_frames)
    assert set(got) <= set(full_frames)  # no frame with changed values


# --- sqlite3: as far as sqlite allows ---------------------------------------------------------

def test_truncated_sqlite_bag_is_read_row_by_row_to_the_damage(tmp_path):
    bag = simulate_bag(tmp_path / 'sq', '--duration', '120', '--storage', 'sqlite3')
    full = list(BagFrameReader(bag))
    db3 = bag_file(bag)
    cut = cut_copy(db3, tmp_path / 'cut.db3', db3.stat().st_size // 2)
    reader = BagFrameReader(cut)
    got = list(reader)
    assert 0 < len(got) < len(full)
    assert set(got) <= set(full)
    assert any('sqlite3 reports damage' in w for w in reader.warnings)
    arrays = BagFrameReader(cut)
    assert sum(len(a) for a in arrays.read_arrays()) == len(got)
    proc, rows = replay_cli(cut, tmp_path)
    assert proc.returncode == EXIT_DATA_PROBLEMS and 'Traceback' not in proc.stderr, \
        proc.stderr
    assert 'damaged input' in proc.stdout and len(rows) > 100
    assert_finite_csv(rows)


# --- garbage under every suffix: one line, exit 1, no traceback ---------------------------------

SUFFIXES = ('.mcap', '.db3', '.log', '.asc', '.blf', '.trc', '.csv', '.mf4')


@pytest.mark.parametrize('suffix', SUFFIXES + ('bag folder',))
def test_garbage_file_gives_one_line_and_exit_1(tmp_path, suffix):
    import random
    rnd = random.Random(8)
    garbage = bytes(rnd.randrange(256) for _ in range(20000))
    if suffix == 'bag folder':
        path = tmp_path / 'bag'
        path.mkdir()
        (path / 'bag_0.db3').write_bytes(garbage)
    else:
        path = tmp_path / f'garbage{suffix}'
        path.write_bytes(garbage)
    for command in ('replay', 'decode'):
        proc = subprocess.run(BRAKE_MONITOR + [command, str(path)], capture_output=True,
                              text=True, timeout=120, cwd=ROOT)
        assert proc.returncode == 1, (command, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and str(path) in lines[0], (command, proc.stderr)
        assert lines[0].startswith(f'brake-monitor {command}: error: ')


def test_mcap_magic_then_garbage_is_one_input_error(tmp_path):
    path = tmp_path / 'magic.mcap'
    path.write_bytes(b'\x89MCAP0\r\n' + bytes(range(256)) * 40)
    proc = subprocess.run(BRAKE_MONITOR + ['replay', str(path)], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 1 and 'Traceback' not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith('brake-monitor replay: error: ')


# --- CAN FD and over-length classic frames: counted apart, never decoded -------------------

def with_fd_lines(src, dest, every=50):
    """Copy a candump log; every ``every``-th CCVS1 line becomes CAN FD, the next 9 bytes."""
    out, changed, seen = [], {'fd': 0, 'overlength': 0}, 0
    for line in src.read_text().splitlines():
        stamp, chan, frame = line.split()
        cid, data = frame.split('#')
        if cid[2:6] == 'FEF1':  # CCVS1: wheel-based speed
            seen += 1
            if seen % every == 0:
                line = f'{stamp} {chan} {cid}##1{data}'
                changed['fd'] += 1
            elif seen % every == 1 and seen > 1:
                line = f'{stamp} {chan} {cid}#{data}FF'
                changed['overlength'] += 1
        out.append(line)
    dest.write_text('\n'.join(out) + '\n')
    return changed


def test_fd_and_nine_byte_lines_are_counted_and_not_decoded(candump, tmp_path):
    odd = tmp_path / 'fd.log'
    changed = with_fd_lines(candump, odd)
    assert changed['fd'] > 5 and changed['overlength'] > 5
    frames = list(LogFrameReader(odd))
    fd = [f for f in frames if f.is_fd]
    assert len(fd) == changed['fd'] and all(len(f.data) == 8 for f in fd)
    for decode in ('frames', 'batch'):
        decoder = J1939Decoder()
        if decode == 'frames':
            values = [v for f in frames for v in decoder.decode(f)]
        else:
            values = decoder.decode_batch(frames).to_values()
        st = decoder.stats
        assert (st.fd_frames, st.overlength) == (changed['fd'], changed['overlength'])
        assert st.frames == len(frames)
        odd_times = {f.timestamp for f in frames if f.is_fd or len(f.data) > 8}
        assert not [v for v in values if v.timestamp in odd_times and v.pgn == 0xFEF1]
    summary = subprocess.run(BRAKE_MONITOR + ['decode', str(odd)], capture_output=True,
                             text=True, timeout=120, cwd=ROOT)
    assert summary.returncode == 0, summary.stderr
    assert (f'CAN FD {changed["fd"]}, over 8 bytes {changed["overlength"]}'
            in summary.stdout)


def test_fd_frames_in_columns_and_console_format(candump, tmp_path):
    odd = tmp_path / 'fd.log'
    changed = with_fd_lines(candump, odd)
    decoder = J1939Decoder()
    for arrays in open_frame_source(odd).read_arrays(1000):
        decoder.decode_arrays(arrays)
    assert (decoder.stats.fd_frames, decoder.stats.overlength) == (changed['fd'],
                                                                   changed['overlength'])
    console = tmp_path / 'console.log'
    console.write_text('(1747706400.000000)  can0  18FEF100  [08]  00 11 22 33 44 55 66 77\n'
                       '(1747706400.000100)  can0  18FEF100   [8]  00 11 22 33 44 55 66 77\n')
    frames = list(LogFrameReader(console))
    assert [f.is_fd for f in frames] == [True, False]


# --- line length is bounded ---------------------------------------------------------------------

def test_a_100_mib_line_is_skipped_with_bounded_memory(candump, tmp_path):
    path = tmp_path / 'long.log'
    lines = candump.read_text().splitlines(keepends=True)
    with open(path, 'w') as f:
        f.writelines(lines[:100])
        stamp = lines[100].split()[0]
        f.write(f'{stamp} can0 18FEF100#')
        block = 'A' * (1 << 20)
        for _ in range(100):
            f.write(block)
        f.write('\n')
        f.writelines(lines[100:])
    reader = LogFrameReader(path)
    tracemalloc.start()
    try:
        n = sum(1 for _ in reader)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert n == len(lines)
    assert reader.malformed == 1 and reader.malformed_examples[0][0] == 101
    assert str(MAX_LINE) in reader.malformed_examples[0][1]
    assert peak < 8 << 20  # the line is 100 MiB; it was never held whole


@pytest.mark.parametrize('suffix', ['.asc', '.csv'])
def test_long_line_in_a_python_can_text_log_is_skipped(candump, tmp_path, suffix):
    """ASC / CSV written by python-can from the simulator's log, one 50 MiB line inserted."""
    import can
    frames = list(LogFrameReader(candump))[:2000]
    plain = tmp_path / f'plain{suffix}'
    with can.Logger(str(plain)) as writer:
        for f in frames:
            writer.on_message_received(can.Message(
                timestamp=f.timestamp, arbitration_id=f.arbitration_id, is_extended_id=True,
                data=f.data))
    lines = plain.read_text().splitlines(keepends=True)
    long = tmp_path / f'long{suffix}'
    with open(long, 'w') as f:
        f.writelines(lines[:20])
        f.write('1' * (50 << 20) + '\n')
        f.writelines(lines[20:])
    reader = LogFrameReader(long)
    tracemalloc.start()
    try:
        got = list(reader)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert got == list(LogFrameReader(plain))
    assert reader.malformed == 1 and reader.malformed_examples[0][0] == 21
    assert peak < 16 << 20


def test_a_bag_whose_only_chunk_is_damaged_names_the_damage_in_its_one_line(tmp_path):
    # found by benchmarks/bench_fuzz.py: bit flips in the one chunk of a short MCAP left only
    # "no CAN frames ... to replay"; the line must say why
    good = simulate_bag(tmp_path / 'short.mcap', '--duration', '60')
    data = bytearray(good.read_bytes())
    for offset in (40820, 65334, 144503):  # the fuzz case: inside the one zstd chunk
        data[offset] ^= 0x10
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    proc, rows = replay_cli(bad, tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert 'Traceback' not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert 'no CAN frames' in lines[0] and 'chunk at byte' in lines[0], lines[0]
    assert rows == []
