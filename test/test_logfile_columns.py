# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Columnar candump ``-l`` reading (``LogFrameReader.read_arrays``) and ``decode`` in columns.

The reference is the line parser (``parse_candump_line`` through ``iter(reader)``), which the
columnar reader must equal exactly: frames (NaN stamps included), order, malformed-line counts
with line numbers, the 4 KiB line bound, strict errors, gzip, CR LF and lone CR line ends. The
files are real files written here (random mixtures of every line kind the parser knows) and
the real recordings of ../shared/data/j1939_real; ``decode`` is compared with a frame-by-frame
decode of the same file written the way the command wrote it before.
"""

import csv
import gzip
import io
import random

from brake_monitor.cli import main
from brake_monitor.errors import InputError
from brake_monitor.frames import iter_frame_arrays
from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.sources.logfile import _CLASSES, _layout, _match, parse_candump_block
from brake_monitor.sources.logfile import _LONG_BYTES, CHUNK_BYTES, LogFrameReader, MAX_LINE
import numpy as np
import pytest

REAL = 'data/j1939_real'
T0 = 1_700_000_000.0


def _hexs(r, k):
    return ''.join(r.choice('0123456789ABCDEFabcdef') for _ in range(k))


def mixed_lines(seed, n=2500):
    """Return candump -l lines: mostly plain, with every other kind the line parser knows."""
    r = random.Random(seed)
    out = [f'({T0:.6f}) can0 18FEF100#0011223344556677']
    for i in range(n):
        t = f'{T0 + i * 0.001:.6f}'
        ids = r.choice(['18FEF100', '0CF00400', '18FEF117', _hexs(r, 8), _hexs(r, 3), '7FF',
                        '800', '20000040', 'E0000000', '1FFFFFFF'])
        data = _hexs(r, 2 * r.randrange(0, 9))
        chan = r.choice(['can0', 'vcan1', 'c(a)n', 'X'])
        k = r.random()
        if k < 0.6:
            line = f'({t}) {chan} {ids}#{data}'
        elif k < 0.64:
            line = f'({t}) {chan} {ids}#R' + r.choice(['', '8', '3'])  # remote
        elif k < 0.67:
            line = f'({t}) {chan} {ids}##1{data}'  # CAN FD
        elif k < 0.69:
            line = f'({t}) {chan} {ids}#{_hexs(r, 16)}_{r.choice("9ABCDEF")}'  # DLC 9..F
        elif k < 0.71:
            line = f'({t}) {chan} {ids}#{data} ' + r.choice('RTrt')  # rx/tx flag
        elif k < 0.73:
            line = f'({t})\t{chan}  {ids}#{data}'  # tab and double space
        elif k < 0.76:
            stamp = r.choice(['nan', '1e300', '-5.0', '1_0.5', 'inf', '.', '1.2.3', '12.', '.5'])
            line = f'({stamp}) {chan} {ids}#{data}'
        elif k < 0.79:
            line = r.choice(['', '   ', 'garbage ' + _hexs(r, 12)])
        elif k < 0.80:
            line = 'x' * r.choice([MAX_LINE - 2, MAX_LINE - 1, MAX_LINE, MAX_LINE + 1,
                                   _LONG_BYTES + 10])
        elif k < 0.81:
            line = '\u00e9' * r.choice([MAX_LINE // 2, MAX_LINE - 1, MAX_LINE])  # 2-byte chars
        elif k < 0.83:
            line = f'({t}) c\u00e4n0 {ids}#{data}'
        elif k < 0.85:
            line = f'({t}) {chan} {ids}#{_hexs(r, 2 * r.randrange(9, 20))}'  # > 8 bytes
        elif k < 0.87:
            line = f'({t}) {chan} {ids}#{_hexs(r, 3)}'  # odd hex digits
        elif k < 0.89:
            line = f'({t}) {chan} {_hexs(r, r.choice([1, 2, 4, 5, 7, 9]))}#{data}'
        elif k < 0.92:
            line = r.choice([f'({t} {chan} {ids}#{data}', f'{t}) {chan} {ids}#{data}'])
        elif k < 0.94:
            line = f'({t}) {chan} {ids}#{data}\x00'
        else:
            line = f'({t}) {chan} {ids}#{data}  '
        out.append(line)
    return out


def write_mixed(path, lines, seed):
    """Write ``lines`` with random LF / CR LF / CR ends (no final newline for odd seeds)."""
    r = random.Random(seed)
    text = ''.join(ln + r.choice(['\n'] * 8 + ['\r\n', '\r']) for ln in lines)
    if seed % 2:
        text = text.rstrip('\r\n')
    data = text.encode('utf-8')
    if seed % 3 == 0:  # one byte that is not UTF-8
        pos = r.randrange(len(data))
        data = data[:pos] + b'\xff' + data[pos + 1:]
    path.write_bytes(gzip.compress(data) if path.suffix == '.gz' else data)
    return path


def by_lines(path, **options):
    """Return (frames, malformed, examples, error) of the line parser (the reference)."""
    reader = LogFrameReader(path, **options)
    frames = []
    try:
        for arrays in iter_frame_arrays(reader, 65536):
            frames += arrays.to_frames()
    except InputError as err:
        return repr(frames), reader.malformed, reader.malformed_examples, str(err)
    return repr(frames), reader.malformed, reader.malformed_examples, None


def by_columns(path, chunk_size=65536, **options):
    """Return the same as :func:`by_lines` through ``read_arrays``."""
    reader = LogFrameReader(path, **options)
    frames = []
    try:
        for arrays in reader.read_arrays(chunk_size):
            assert len(arrays) <= chunk_size
            frames += arrays.to_frames()
    except InputError as err:
        return repr(frames), reader.malformed, reader.malformed_examples, str(err)
    return repr(frames), reader.malformed, reader.malformed_examples, None


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('suffix', ['.log', '.log.gz'])
def test_columns_equal_the_line_parser_on_mixed_lines(tmp_path, seed, suffix):
    path = write_mixed(tmp_path / f'mixed{suffix}', mixed_lines(seed), seed)
    want = by_lines(path)
    assert want[1] > 100  # the file has plenty of malformed lines
    assert by_columns(path) == want
    assert by_columns(path, chunk_size=333) == want
    assert by_columns(path, strict=True) == by_lines(path, strict=True)


def test_columns_equal_the_line_parser_on_real_recordings(shared_dir):
    for path in sorted((shared_dir / REAL).glob('*.log')):
        want = by_lines(path)
        assert by_columns(path) == want, path.name
        assert want[0] != '[]'


def test_blocks_of_plain_lines_and_lines_across_blocks(tmp_path):
    """Several CHUNK_BYTES blocks, a line longer than _LONG_BYTES, out-of-range IDs."""
    lines = [f'({T0 + i * 0.0005:.6f}) can{i % 3} {0x18FEF100 + i % 7:08X}#'
             f'{(i * 2654435761) & 0xFFFFFFFFFFFFFFFF:016X}' for i in range(200_000)]
    lines[70_000] = f'({T0:.6f}) can0 C0000000#00'  # 29-bit ID out of range: malformed
    lines[90_001] = f'({T0:.6f}) can0 800#00'  # 11-bit ID out of range: malformed
    lines[100_000] = 'y' * (3 * _LONG_BYTES)  # dropped in pieces
    path = tmp_path / 'big.log'
    path.write_text('\n'.join(lines) + '\n')
    assert path.stat().st_size > 2 * CHUNK_BYTES
    want = by_lines(path)
    got = by_columns(path)
    assert got == want
    assert got[1] == 3 and [n for n, _ in got[2]] == [70_001, 90_002, 100_001]


def test_time_stamps_are_those_float_gives():
    """Time stamps are numpy's correctly rounded conversion, as float(): 20,000 stamps."""
    r = random.Random(5)
    stamps = [f'{r.randrange(10 ** 10)}.{r.randrange(10 ** 6):06d}' for _ in range(10_000)]
    stamps += [f'{r.randrange(1000)}.{r.randrange(10 ** 9)}' for _ in range(10_000)]
    block = ''.join(f'({s}) can0 18FEF100#00\n' for s in stamps).encode()
    parsed = parse_candump_block(block)
    assert parsed.other.size == 0
    assert parsed.arrays.timestamp.tolist() == [float(s) for s in stamps]


def test_truncated_gzip_gives_the_lines_before_the_damage(tmp_path):
    lines = [f'({T0 + i * 0.001:.6f}) can0 18FEF100#{i % 256:02X}' for i in range(20_000)]
    data = gzip.compress(('\n'.join(lines) + '\n').encode())
    path = tmp_path / 'cut.log.gz'
    path.write_bytes(data[:len(data) * 2 // 3])
    reader = LogFrameReader(path)
    got = []
    with pytest.raises(InputError, match='cannot read'):
        for arrays in reader.read_arrays():
            got += arrays.to_frames()
    assert 0 < len(got) < len(lines)
    assert [f.data[0] for f in got] == [i % 256 for i in range(len(got))]


# --- decode: the columnar command equals frame-by-frame decoding ----------------------------

def frame_by_frame_csv(path):
    """Return the CSV that decode wrote when it decoded frame by frame (its former loop)."""
    cfg = load_j1939_config(())
    decoder = J1939Decoder(cfg.table(), bam_timeout_s=cfg.bam_timeout_s)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(('timestamp', 'pgn', 'source_address', 'spn', 'name', 'value', 'unit'))
    for frame in LogFrameReader(path):
        for v in decoder.decode(frame):
            writer.writerow((f'{v.timestamp:.6f}', v.pgn, v.source_address,
                             '' if v.spn is None else v.spn, v.name,
                             format(v.value, '.12g'), v.unit))
    return out.getvalue()


def test_decode_csv_equals_frame_by_frame(shared_dir, tmp_path, capsys):
    paths = sorted((shared_dir / REAL).glob('*.log'))
    paths.append(write_mixed(tmp_path / 'mixed.log', mixed_lines(7), 8))
    for path in paths:
        out = tmp_path / 'out.csv'
        assert main(['decode', str(path), '--csv', str(out)]) == 0
        capsys.readouterr()
        assert out.read_text() == frame_by_frame_csv(path), path.name


def _plain_by_hand(line, lay):
    """Return whether ``line`` (bytes, no newline) is plain in layout ``lay``, byte by byte."""
    if len(line) != lay.length:
        return False
    for col, byte in enumerate(line):
        if col == 0:
            ok = byte == ord('(')
        elif col in (lay.p1, lay.p2, lay.p3, lay.p4):
            ok = byte == {lay.p1: ord(')'), lay.p2: 32, lay.p3: 32, lay.p4: ord('#')}[col]
        elif col == lay.dot:
            ok = byte == ord('.')
        elif col < lay.p1:
            ok = chr(byte) in '0123456789'
        elif col < lay.p3:
            ok = 33 <= byte <= 126
        else:
            ok = chr(byte) in '0123456789abcdefABCDEF'
        if not ok:
            return False
    return True


def test_byte_class_check_takes_exactly_the_plain_lines():
    # every byte value in every column of a plain line: the vectorised class check
    # (bytes.translate + OR/XOR, sources/logfile._match) against a byte-by-byte reference;
    # what it takes is decoded in columns, what it leaves goes to the line parser
    base = b'(1700000000.000500) can0 18FEF100#0011223344556677'
    lay = _layout(np.frombuffer(base, np.uint8))
    lines = [base]
    for col in range(len(base)):
        for byte in range(256):
            if byte != 10:
                lines.append(base[:col] + bytes([byte]) + base[col + 1:])
    text = b''.join(line + b'\n' for line in lines)
    classes = np.frombuffer(text.translate(_CLASSES), np.uint8).reshape(len(lines), -1)
    got = _match(classes, lay).tolist()
    assert got == [_plain_by_hand(line, lay) for line in lines]
    assert got[0] and 0 < sum(got) < len(lines)
    got_no_newline = _match(np.ascontiguousarray(classes[:, :-1]), lay).tolist()
    assert got_no_newline == got
