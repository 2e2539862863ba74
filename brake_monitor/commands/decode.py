# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor decode FILE``: decode the J1939 traffic of a ROS 2 bag or a CAN log file.

With ``--csv OUT`` (``-`` = stdout) one row per decoded value, columns
``timestamp,pgn,source_address,spn,name,value,unit`` (SPN values in their J1939 units, as the
decoder gives them; PGN and source address in decimal; SPN empty for proprietary signals).
Without it, a summary: frames, per-PGN counts and rates, source addresses, missing (not
available / error / invalid / truncated, per SPN) and error counts.
"""

from contextlib import contextmanager
import csv
import io
import sys

from brake_monitor.errors import ConfigError, InputError
import numpy as np

HELP = 'Decode the J1939 frames of a bag or CAN log file (CSV or summary).'


def add_arguments(parser):
    """Add the decode options."""
    parser.add_argument('file', metavar='FILE',
                        help='ROS 2 bag (directory, .mcap, .db3) or CAN log file (candump -l '
                             'or console, .asc, .blf, .trc, .csv, .mf4, .gz)')
    parser.add_argument('--pgn', action='append', default=[], metavar='PGN',
                        help='only this PGN (decimal, 0x hex or acronym such as EEC1); '
                             'repeatable')
    parser.add_argument('--csv', metavar='OUT',
                        help='write one row per decoded value to OUT (- for stdout)')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic in a bag, with or without the leading / '
                             '(default: source.bag_topic of --params, from_can_bus)')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file with can_ingest j1939.* settings (proprietary '
                             'PGNs) over the package defaults; repeatable')
    parser.add_argument('--strict', action='store_true',
                        help='a malformed log line is fatal (default: counted and skipped)')


def _decoder(param_files, parameters=None):
    """
    Return the decoder of the package's j1939 settings plus ``param_files`` (as can_ingest).

    ``parameters``: the ParameterSet of those files when already loaded (read once).
    """
    from brake_monitor.j1939.config import J1939Config, NODE
    from brake_monitor.j1939.decoder import J1939Decoder
    from brake_monitor.settings.files import load_parameters
    if parameters is None:
        parameters = load_parameters(param_files)
    cfg = J1939Config.from_params(parameters.for_node(NODE),
                                  source=', '.join(str(f) for f in param_files) or None)
    return J1939Decoder(cfg.table(), bam_timeout_s=cfg.bam_timeout_s)


def parse_pgns(items, table):
    """Return the set of PGNs named by ``items`` (numbers or acronyms of ``table``)."""
    by_name = {d.acronym.upper(): d.pgn for d in table.definitions()}
    pgns = set()
    for item in items:
        for text in item.split(','):
            text = text.strip()
            if not text:
                continue
            if text.upper() in by_name:
                pgns.add(by_name[text.upper()])
                continue
            try:
                pgn = int(text, 0)
            except ValueError:
                raise ConfigError('--pgn', f'{text!r} is neither a number nor a known acronym '
                                  f'({", ".join(sorted(by_name))})') from None
            if not 0 <= pgn <= 0x3FFFF:
                raise ConfigError('--pgn', f'{text} is outside 0..0x3FFFF')
            pgns.add(pgn)
    return pgns


def _open_source(args, parameters=None):
    from brake_monitor.commands.replay import bag_topic
    from brake_monitor.settings.files import load_parameters
    from brake_monitor.sources import open_frame_source
    if parameters is None:
        parameters = load_parameters(args.params)
    topic = bag_topic(args.topic, parameters)
    return open_frame_source(args.file, bag_options={'topic': topic},
                             log_options={'strict': args.strict})


def _batches(source, decoder, ids):
    """
    Yield the DecodedBatch of each chunk of ``source`` (``read_arrays``, numpy throughout).

    The 29-bit identifiers of non-error frames seen are added to ``ids``. Same values,
    order and counters as decoding frame by frame (:func:`decode_arrays`).
    """
    from brake_monitor.j1939.batch import decode_arrays
    for arrays in source.read_arrays():
        extended = arrays.arbitration_id[arrays.is_extended & ~arrays.is_error]
        if extended.size:
            # return_counts: a bare np.unique imports numpy.ma (numpy 2.3+; start-up time)
            ids.update(np.unique(extended, return_counts=True)[0].tolist())
        yield decode_arrays(decoder, arrays)


def _csv_field(text):
    """Return ``text`` as one CSV field (quoted as csv.writer would)."""
    if text == '':
        return ''
    buf = io.StringIO()
    csv.writer(buf, lineterminator='\n').writerow((text,))
    return buf.getvalue()[:-1]


def _column_parts(c):
    """Return the per-row ``,pgn,sa,spn,name,`` and ``value,unit`` strings of one column."""
    spn = '' if c.spn is None else c.spn
    name = _csv_field(c.name)
    addresses, where = np.unique(c.source_address, return_inverse=True)
    mids = np.array([f',{c.pgn},{a},{spn},{name},' for a in addresses.tolist()],
                    dtype=object)[where.reshape(-1)]
    unit = ',' + _csv_field(c.unit)
    bits, where = np.unique(c.value.view(np.int64), return_inverse=True)
    tails = np.array([format(v, '.12g') + unit for v in bits.view(np.float64).tolist()],
                     dtype=object)[where.reshape(-1)]
    return mids, tails


def csv_text(batch, pgns=None):
    """
    Return ``(text, rows)``: the CSV rows of ``batch`` (columns of the ``--csv`` header).

    Rows in frame order, signal order within a frame (as frame-by-frame decoding gives them);
    ``%.6f`` time stamps and ``.12g`` values, each distinct value formatted once per signal.
    """
    cols = [c for c in batch.columns.values() if pgns is None or c.pgn in pgns]
    if not cols:
        return '', 0
    index = np.concatenate([c.index for c in cols])
    which = np.concatenate([np.full(len(c.index), k, np.int64) for k, c in enumerate(cols)])
    order = np.lexsort((which, index))
    index = index[order]
    parts = [_column_parts(c) for c in cols]
    mids = np.concatenate([m for m, _ in parts])[order]
    tails = np.concatenate([t for _, t in parts])[order]
    first = np.r_[True, index[1:] != index[:-1]]
    ts = np.concatenate([c.timestamp for c in cols])[order]
    stamps = np.array(['%.6f' % t for t in ts[first].tolist()], dtype=object)
    stamps = stamps[np.cumsum(first) - 1]
    rows = zip(stamps.tolist(), mids.tolist(), tails.tolist())
    return '\n'.join(map(''.join, rows)) + '\n', index.size


# -- vectorised CSV rows (issue 11: the same text as csv_text, built without Python per row) ----


def _byte_matrix(texts):
    """Return ``texts`` (bytes) as an ``N x W`` uint8 matrix, NUL-padded."""
    table = np.array(texts, dtype=bytes)
    if table.dtype.itemsize == 0:
        table = table.astype('S1')
    return table.view(np.uint8).reshape(len(texts), table.dtype.itemsize)


def stamp_matrix(ts):
    """
    Return the ``%.6f`` texts of time stamps ``ts`` as a NUL-padded uint8 matrix (one row each).

    Whole seconds and microseconds by numpy for 0 <= t < 1e15 (``t - floor(t)`` is exact; the
    microseconds are rounded from ``frac * 1e6``, whose error is below 1e-9, so only values
    within 1e-6 of a half microsecond, and the rest of the range, go through ``'%.6f' % t``).
    """
    ts = np.asarray(ts, np.float64)
    with np.errstate(invalid='ignore'):  # non-finite stamps go the slow way below
        whole = np.floor(ts)
        micro_f = (ts - whole) * 1e6
        below = np.floor(micro_f)
        fast = (ts >= 0) & (ts < 1e15) & (np.abs(micro_f - below - 0.5) > 1e-6)
        micro = np.where(fast, np.where(micro_f - below > 0.5, below + 1, below), 0)
    micro = micro.astype(np.int64)
    whole_i = np.where(fast, whole, 0).astype(np.int64)
    carry = micro >= 1_000_000
    whole_i += carry
    micro[carry] -= 1_000_000
    micro[~fast] = 0
    change = np.r_[True, whole_i[1:] != whole_i[:-1]] if ts.size else np.zeros(0, bool)
    seconds = _byte_matrix([b'%d.' % w for w in whole_i[change].tolist()] or [b''])
    width = seconds.shape[1]
    mat = np.empty((ts.size, width + 6), np.uint8)
    mat[:, :width] = seconds[np.cumsum(change) - 1]
    mat[:, width:width + 3] = _DIGITS3[micro // 1000]
    mat[:, width + 3:] = _DIGITS3[micro % 1000]
    slow = np.flatnonzero(~fast)
    if slow.size:
        texts = _byte_matrix([b'%.6f' % t for t in ts[slow].tolist()])
        if texts.shape[1] > mat.shape[1]:
            mat = np.pad(mat, ((0, 0), (0, texts.shape[1] - mat.shape[1])))
        mat[slow] = 0
        mat[slow, :texts.shape[1]] = texts
    return mat


#: ``000`` .. ``999`` as a 1000 x 3 uint8 matrix (microsecond digits by table look-up).
_DIGITS3 = np.array([b'%03d' % i for i in range(1000)]).view(np.uint8).reshape(1000, 3)


def _object_array(items):
    """Return ``items`` as a 1-d object array (numpy would make bytes of equal length 2-d)."""
    out = np.empty(len(items), object)
    out[:] = items
    return out


def _stamp_texts(ts):
    """Return the ``%.6f`` texts of ``ts`` as ``(bytes, offsets)`` (by :func:`stamp_matrix`)."""
    mat = stamp_matrix(ts)
    n, width = mat.shape
    if n == 0 or mat[:, -1].all():  # every text of the full width: no padding to remove
        return mat.tobytes(), np.arange(0, (n + 1) * width, width, dtype=np.int64)
    lengths = np.count_nonzero(mat, axis=1)
    return mat[mat != 0].tobytes(), np.r_[0, np.cumsum(lengths)].astype(np.int64)


class ValueTexts:
    """
    The ``value,unit`` + newline texts (bytes) of one signal's distinct values, across batches.

    Keyed by the float64 bit pattern (``-0.0`` and ``0.0`` stay apart, as format gives them);
    each distinct value of a recording is formatted once (``.12g``). ``texts`` (a list of
    bytes) holds them in the order they were first seen; :meth:`index` gives each value's
    position there: a direct-mapped hash table (numpy, multiplicative hash of the bits) finds
    most values, the sorted keys (``searchsorted``) the others. After ``MAX_KEPT`` distinct
    values the cache starts again (bounded memory on a recording of ever-new values).
    """

    MAX_KEPT = 1 << 16
    #: Largest hash table (slots); it grows to twice the distinct values up to this.
    MAX_SLOTS = 1 << 16
    _MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)  # 2**64 / golden ratio (Fibonacci hashing)

    def __init__(self, unit_field):
        self._suffix = ',' + unit_field + '\n'
        self.reset()

    def reset(self):
        """Forget the texts formatted so far."""
        self.bits = np.zeros(0, np.int64)  # sorted keys
        self.ids = np.zeros(0, np.int64)  # position in ``texts`` of each sorted key
        self.texts = []
        self._rehash(1 << 10)

    def _slots(self, bits):
        """Return the hash table slot of each of ``bits`` (int64)."""
        return ((bits.view(np.uint64) * self._MULTIPLIER) >> np.uint64(64 - self._shift)).astype(
            np.intp)

    def _rehash(self, size):
        """Make a hash table of ``size`` slots (a power of 2) holding the sorted keys."""
        self._shift = size.bit_length() - 1
        self._slot_ids = np.full(size, -1, np.int64)
        self._slot_bits = np.zeros(size, np.int64)
        self._store(self.bits, self.ids)

    def _store(self, bits, ids):
        """Put keys ``bits`` with their ``ids`` into the hash table (a later key wins a slot)."""
        slots = self._slots(bits)
        self._slot_bits[slots] = bits
        self._slot_ids[slots] = ids

    def index(self, values):
        """Return the position in ``texts`` of each of ``values`` (new values formatted first)."""
        bits = np.ascontiguousarray(values, np.float64).view(np.int64)
        slots = self._slots(bits)
        ids = self._slot_ids[slots]
        miss = (self._slot_bits[slots] != bits) | (ids < 0)
        if miss.any():
            texts = self.texts
            ids[miss] = self._sorted_index(bits[miss])
            if self.texts is not texts:  # the cache started again: the hits' ids are stale
                return self._sorted_index(bits)
        return ids

    def _sorted_index(self, bits):
        """Return the ids of keys ``bits`` by the sorted keys, adding the new ones."""
        pos = np.searchsorted(self.bits, bits)
        known = pos < self.bits.size
        known[known] = self.bits[pos[known]] == bits[known]
        if not known.all():
            new = np.unique(bits[~known], return_counts=True)[0]
            if self.texts and len(self.texts) + new.size > self.MAX_KEPT:
                self.reset()
                return self._sorted_index(bits)
            suffix = self._suffix
            ids = np.arange(len(self.texts), len(self.texts) + new.size)
            self.texts += [(format(v, '.12g') + suffix).encode('utf-8')
                           for v in new.view(np.float64).tolist()]
            order = np.argsort(np.concatenate([self.bits, new]), kind='stable')
            self.bits = np.concatenate([self.bits, new])[order]
            self.ids = np.concatenate([self.ids, ids])[order]
            pos = np.searchsorted(self.bits, bits)
            size = self._slot_ids.size
            if size < self.MAX_SLOTS and 2 * self.bits.size > size:
                self._rehash(min(self.MAX_SLOTS, 1 << (2 * self.bits.size - 1).bit_length()))
        ids = self.ids[pos]
        self._store(bits, ids)
        return ids


def _arrow():
    """Return pyarrow, or None when it is not installed (the bytes.join encoder then)."""
    try:
        import pyarrow
    except ImportError:
        return None
    return pyarrow


class CsvRows:
    """
    The ``--csv`` rows of decoded batches as bytes (same text as csv_text).

    A row is three pieces: the time stamp (one text per frame, by :func:`stamp_matrix`),
    ``,pgn,sa,spn,name,`` (one per signal and source address) and ``value,unit`` + newline
    (one per distinct value of a signal, :class:`ValueTexts`). Each text is built once; numpy
    computes which piece goes where, and one ``take`` over all pieces (pyarrow, a dependency
    of the fleet tables: a variable-length gather in C++) copies them into the rows. Without
    pyarrow (``arrow=False`` or not installed) the pieces are joined by ``bytes.join``
    (same bytes, about 3x slower). No NUL-padded byte matrix in either.
    """

    def __init__(self, pgns=None, arrow=True):
        self.pgns = pgns
        self._values = {}
        self._mids = {}
        self._pa = _arrow() if arrow else None
        self._binary = {}  # cache key -> (text list, its length then, pyarrow array)

    def _mid_table(self, c):
        """Return the 256 ``,pgn,sa,spn,name,`` texts of column ``c`` (sa = 0..255)."""
        key = (c.pgn, c.spn, c.name)
        table = self._mids.get(key)
        if table is None:
            spn = '' if c.spn is None else c.spn
            name = _csv_field(c.name)
            table = self._mids[key] = [f',{c.pgn},{a},{spn},{name},'.encode('utf-8')
                                       for a in range(256)]
        return table

    def _mid_pieces(self, c):
        """
        Return ``(cache key, texts, row indices)``: the ``,pgn,sa,spn,name,`` piece of each row.

        J1939 addresses (0..255) index a table of 256 kept per signal; other numbers (a
        hand-built batch) get texts of their own (cache key None).
        """
        sa = c.source_address
        if not sa.size or (0 <= sa.min() and sa.max() < 256):
            return ('mid', c.pgn, c.spn, c.name), self._mid_table(c), sa
        addresses, where = np.unique(sa, return_inverse=True)
        spn = '' if c.spn is None else c.spn
        name = _csv_field(c.name)
        return None, [f',{c.pgn},{a},{spn},{name},'.encode('utf-8')
                      for a in addresses.tolist()], where.reshape(-1)

    def _value_pieces(self, c):
        """Return ``(cache key, texts, row indices)``: the ``value,unit`` + newline pieces."""
        key = (c.pgn, c.spn, c.name, c.unit)
        texts = self._values.get(key)
        if texts is None:
            texts = self._values[key] = ValueTexts(_csv_field(c.unit))
        where = texts.index(c.value)
        return ('value',) + key, texts.texts, where

    def encode(self, batch):
        """Return ``(data, rows)``: the CSV rows of ``batch`` (``data`` bytes-like)."""
        cols = [c for c in batch.columns.values() if self.pgns is None or c.pgn in self.pgns]
        if not cols:
            return b'', 0
        index = np.concatenate([c.index for c in cols])
        # stable: rows of one frame keep the columns' (signal-table) order, as lexsort gave
        order = np.argsort(index, kind='stable')
        index = index[order]
        n = index.size
        first = np.r_[True, index[1:] != index[:-1]]
        ts = np.concatenate([c.timestamp for c in cols])[order][first]
        stamps = _stamp_texts(ts)
        tables = []  # (cache key, text list), in the order of the pieces' numbering
        mid_rows, value_rows = [], []
        at = len(ts)
        for c in cols:
            for rows, (key, texts, where) in ((mid_rows, self._mid_pieces(c)),
                                              (value_rows, self._value_pieces(c))):
                rows.append(where + at)
                tables.append((key, texts))
                at += len(texts)
        pieces = np.empty(3 * n, np.int64)
        pieces[0::3] = np.cumsum(first) - 1
        pieces[1::3] = np.concatenate(mid_rows)[order]
        pieces[2::3] = np.concatenate(value_rows)[order]
        if self._pa is not None:
            return self._arrow_take(stamps, tables, pieces), n
        data, offsets = stamps
        texts = [data[a:b] for a, b in zip(offsets[:-1].tolist(), offsets[1:].tolist())]
        for _, t in tables:
            texts += t
        return b''.join(_object_array(texts)[pieces].tolist()), n

    # -- pyarrow: the pieces as large_binary arrays, gathered by one take ---------------------

    def _from_buffers(self, data, offsets):
        """Return the large_binary array of ``data`` cut at ``offsets`` (int64, n + 1)."""
        pa = self._pa
        return pa.Array.from_buffers(pa.large_binary(), len(offsets) - 1, [
            None, pa.py_buffer(np.ascontiguousarray(offsets, np.int64)), pa.py_buffer(data)])

    def _texts_array(self, texts):
        """Return the large_binary array of the bytes in list ``texts``."""
        lengths = np.fromiter(map(len, texts), np.int64, len(texts))
        return self._from_buffers(b''.join(texts), np.r_[0, np.cumsum(lengths)])

    def _arrow_array(self, key, texts):
        """
        Return the array of text list ``texts``; kept under ``key`` across batches.

        A kept list that has grown (new values) gets only its new texts converted and
        appended; a different list under the key (ValueTexts reset) is converted whole.
        """
        if key is None:
            return self._texts_array(texts)
        kept = self._binary.get(key)
        if kept is not None and kept[0] is texts and kept[1] == len(texts):
            return kept[2]
        if kept is not None and kept[0] is texts:
            array = self._pa.concat_arrays([kept[2], self._texts_array(texts[kept[1]:])])
        else:
            array = self._texts_array(texts)
        self._binary[key] = (texts, len(texts), array)
        return array

    def _arrow_take(self, stamps, tables, pieces):
        """Return the bytes of ``pieces`` (numbers into stamps, then ``tables``) gathered."""
        pa = self._pa
        table = pa.concat_arrays([self._from_buffers(*stamps)] +
                                 [self._arrow_array(key, t) for key, t in tables])
        rows = table.take(pa.Array.from_buffers(pa.int64(), len(pieces),
                                                [None, pa.py_buffer(pieces)]))
        _, offsets, data = rows.buffers()
        bounds = np.frombuffer(offsets, np.int64)[[rows.offset, rows.offset + len(rows)]]
        return memoryview(data)[int(bounds[0]):int(bounds[1])]


@contextmanager
def _csv_output(target):
    """
    Yield the CSV stream: stdout for ``-``, else a file renamed to ``target`` on success.

    The file is written under a temporary name beside ``target`` (``PendingOutput``): a
    decode that fails leaves no partial CSV behind, and an older file there stays as it was.
    """
    if target == '-':
        yield sys.stdout
        return
    from brake_monitor.sources.paths import PendingOutput, printable
    pending = PendingOutput(target)
    try:
        out = open(pending.temp, 'w', newline='', encoding='utf-8')
    except OSError as err:
        raise InputError(f'{printable(target)}: cannot write CSV: {err.strerror}') from None
    try:
        with out:
            yield out
    except BaseException:
        pending.discard()
        raise
    pending.commit()


def _byte_writer(out):
    """Return a function writing bytes to text stream ``out`` (its buffer when it has one)."""
    buffer = getattr(out, 'buffer', None)
    if buffer is None:
        return lambda data: out.write(bytes(data).decode('utf-8'))
    out.flush()

    def write(data):
        buffer.write(data)
    return write


def _print_warnings(source):
    """Print the damage the source read past (a truncated or corrupt file) to stderr."""
    from brake_monitor.sources.paths import printable
    for warning in source.warnings:
        print(f'brake-monitor decode: warning: {printable(warning)}', file=sys.stderr)


def _status(source):
    """Return EXIT_DATA_PROBLEMS when the source read past damage, else 0."""
    from brake_monitor.errors import EXIT_DATA_PROBLEMS
    return EXIT_DATA_PROBLEMS if source.warnings else 0


def run(args):
    """Decode the file; write CSV rows or print the summary. Return 0 (3: damage read past)."""
    from brake_monitor.sources.paths import printable
    from brake_monitor.settings.files import load_parameters
    parameters = load_parameters(args.params)
    decoder = _decoder(args.params, parameters)
    pgns = parse_pgns(args.pgn, decoder.table) if args.pgn else None
    source = _open_source(args, parameters)
    rows = 0
    ids = set()
    if args.csv:
        with _csv_output(args.csv) as out:
            write = _byte_writer(out)
            write(b'timestamp,pgn,source_address,spn,name,value,unit\n')
            encoder = CsvRows(pgns)
            for batch in _batches(source, decoder, ids):
                data, n = encoder.encode(batch)
                write(data)
                rows += n
            decoder.finish()
        _print_warnings(source)
        skipped = source.malformed
        if skipped:
            print(f'{printable(args.file)}: {skipped} malformed line(s) skipped, first: line '
                  f'{source.malformed_examples[0][0]}: {source.malformed_examples[0][1]}',
                  file=sys.stderr)
        if args.csv != '-':
            print(f'{printable(args.csv)}: {rows} values', file=sys.stderr)
        return _status(source)
    values = {}
    for batch in _batches(source, decoder, ids):
        for c in batch.columns.values():
            if pgns is None or c.pgn in pgns:
                key = (c.pgn, c.spn, c.name, c.unit)
                values[key] = values.get(key, 0) + len(c.value)
    decoder.finish()
    _print_warnings(source)
    print(format_summary(printable(args.file), source, decoder, values, pgns, ids))
    return _status(source)


def _addr(sa):
    return f'0x{sa:02X}'


def format_summary(name, source, decoder, values, pgns=None, ids=()):
    """Return the text summary of a decoded file."""
    st = decoder.stats
    table = decoder.table
    acronyms = {d.pgn: d.acronym for d in table.definitions()}
    duration = st.duration_s
    lines = [f'{name} ({source.format})']
    rate = f', {st.frames / duration:.1f} frames/s' if duration > 0 else ''
    when = ''
    if st.first_timestamp is not None and duration > 0:
        when = f', t = {st.first_timestamp:.6f} .. {st.last_timestamp:.6f}'
    lines.append(f'frames: {st.frames} in {duration:.3f} s{rate}{when}')
    if not source.timed:
        lines.append('time stamps: none in file (rates not available)')
    lines.append(f'J1939 (29-bit): {st.j1939_frames}, 11-bit (skipped): {st.non_j1939}, '
                 f'error frames: {st.error_frames}, remote: {st.remote_frames}, '
                 f'malformed: {st.malformed}, unknown PGN: {st.unknown_pgn}')
    if st.fd_frames or st.overlength:
        lines.append(f'not classic CAN (skipped, not decoded): CAN FD {st.fd_frames}, '
                     f'over 8 bytes {st.overlength}')
    if source.warnings:
        lines.append(f'damaged input: {len(source.warnings)} warning(s), read past (stderr)')
    skipped = source.malformed
    if skipped:
        line, reason = source.malformed_examples[0]
        lines.append(f'log lines malformed and skipped: {skipped} (first: line {line}: '
                     f'{reason})')
    if st.reassembled:
        lines.append('reassembled by BAM: ' + ', '.join(
            f'{acronyms.get(p, p)} {n}' for p, n in sorted(st.reassembled.items())))
    lines.append('')
    lines.append(f'{"PGN":>6} {"hex":>7}  {"name":<8} {"frames":>8} {"per s":>8}  sources')
    sources_of = _sources_per_pgn(ids)
    for pgn, count in sorted(st.per_pgn.items()):
        if pgns is not None and pgn not in pgns:
            continue
        per_s = f'{count / duration:8.2f}' if duration > 0 else f'{"n/a":>8}'
        srcs = ' '.join(_addr(sa) for sa in sorted(sources_of.get(pgn, ())))
        lines.append(f'{pgn:>6} {pgn:>#7x}  {acronyms.get(pgn, "?"):<8} {count:>8} {per_s}  '
                     f'{srcs}')
    lines.append('')
    lines.append('source addresses: ' + ', '.join(
        f'{_addr(sa)} ({n})' for sa, n in sorted(st.per_source.items())))
    if st.malformed_per_source:
        lines.append('malformed frames per source: ' + ', '.join(
            f'{_addr(sa)} ({n})' for sa, n in sorted(st.malformed_per_source.items())))
    lines.append('')
    lines.append(f'decoded values: {sum(values.values())}')
    names = {}
    for d in table.definitions():
        for s in d.signals:
            names.setdefault(s.key, (d.pgn, s.name))
    for (pgn, spn, sname, unit), n in sorted(values.items(), key=_value_order):
        label = f'SPN {spn}' if spn is not None else 'proprietary'
        lines.append(f'  {acronyms.get(pgn, pgn)} {label} {sname} [{unit}]: {n}')
    missing = _missing(st, names, pgns)
    lines.append(f'missing values: {sum(m[2] for m in missing)}')
    for key, sname, total, parts in missing:
        label = f'SPN {key}' if isinstance(key, int) else 'proprietary'
        lines.append(f'  {label} {sname}: {total} ({parts})')
    return '\n'.join(lines)


def _spn_order(key):
    return (0, key, '') if isinstance(key, int) else (1, 0, str(key))


def _value_order(item):
    (pgn, spn, name, _), _ = item
    return (pgn, _spn_order(spn if spn is not None else name))


def _missing(st, names, pgns):
    kinds = (('not available', st.spn_not_available), ('error', st.spn_error),
             ('invalid', st.spn_invalid), ('truncated', st.spn_truncated))
    keys = set()
    for _, counts in kinds:
        keys.update(counts)
    out = []
    for key in sorted(keys, key=_spn_order):
        pgn, sname = names.get(key, (None, str(key)))
        if pgns is not None and pgn not in pgns:
            continue
        parts = [f'{label} {counts[key]}' for label, counts in kinds if counts.get(key)]
        out.append((key, sname, sum(c.get(key, 0) for _, c in kinds), ', '.join(parts)))
    return out


def _sources_per_pgn(ids):
    """Return {pgn: {source addresses}} of the 29-bit identifiers ``ids``."""
    from brake_monitor.j1939.signals import pgn_of
    out = {}
    for can_id in ids:
        pgn, sa, _, _ = pgn_of(can_id & 0x1FFFFFFF)
        out.setdefault(pgn, set()).add(sa)
    return out
