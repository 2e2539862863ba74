# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: J1939 decoder frames/s against cantools decoding the same frames with a DBC.

Fair comparison, one process, one machine, same frames, every value checked:

- the frames: ``--frames`` single-frame J1939 messages of the 13 single-frame groups of the
  signal table (EEC1, CCVS1, ETC2, ERC1, EBC1, EBC5, VP, VDS, AMB, CVW, VDHR, TCO1, TIRE1),
  encoded by our encoder from random in-range values, sent from several source addresses and
  priorities (as on a real truck); every SPN holds a valid value, so both decoders produce every
  signal value of every frame. Before timing, every value of every path is checked equal to
  cantools' (same frame, same signal, exact float equality) and the counts are compared;
- the DBC: written from the same signal table (same start bits, lengths, scaling); cantools
  loads it with ``frame_id_mask=0x03FFFF00`` so that the PGN matches whatever the priority and
  source address (J1939: match on PGN, not the whole identifier);
- cantools, two ways: ``db.get_message_by_frame_id(id, force_extended_id=True).decode(data,
  decode_choices=False)`` (the masked lookup + decode; ``db.decode_message`` would be the
  one-call API, but cantools 45 looks its identifier up without ``frame_id_mask`` and raises
  KeyError for any source address but the DBC's), and its fastest form: the message looked up
  once per identifier (a cache, as our decoder keeps one) and ``message.decode_simple(data,
  decode_choices=False)``. cantools gets its input as prepared ``(id, bytes)`` pairs;
- ours, decoding (values in the SPN's J1939 unit, with the not-available / error / range
  checks and per-SPN counters cantools does not do): ``J1939Decoder.decode_arrays`` on
  columnar frames (:class:`FrameArrays`, what ``BagFrameReader.read_arrays`` yields: the bag
  replay hot path), ``decode_batch`` on a list of CanFrame, and ``decode`` one frame at a time;
- ours, decoding + SI measurements (source selection): ``J1939Ingest.feed_arrays`` (columnar
  result), the same plus ``to_list()`` (one Measurement object each), ``feed`` per frame;
- bag replay, end to end (``--no-bag`` skips it): the same frames in an MCAP bag written once;
  ``read_arrays`` + ``decode_arrays`` / + ``feed_arrays`` against iterating CanFrames with
  ``BagFrameReader`` (our fastest frame reader) + cantools' fastest decode;
- each timing is the best of ``--repeat`` rounds; in each round every candidate runs once, in
  turn, so that other load on the machine affects all alike.

Usage: ``python benchmarks/bench_decoder.py [--frames 200000] [--repeat 7] [--no-bag]``.
"""

import argparse
from pathlib import Path
import platform
import random
import sys
import tempfile
import time

from brake_monitor.frames import FrameArrays
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import J1939Encoder
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.j1939.signals import make_id, STANDARD_PGNS

MASK = 0x03FFFF00  # PGN bits of a 29-bit identifier (EDP, DP, PF, PS): priority and SA ignored

SOURCES = {  # PGN acronym -> source addresses seen for it on real trucks (signals.md, logs)
    'EEC1': (0x00, 0x21), 'CCVS1': (0x00, 0x17, 0x21, 0x31), 'ERC1': (0x0F, 0x29, 0x10),
    'ETC2': (0x03,), 'EBC1': (0x0B,), 'EBC5': (0x0B,), 'TCO1': (0xEE,),
}


def dbc_text(definitions):
    """Return a DBC with one message per definition, written from the signal table."""
    lines = ['VERSION ""', '', 'NS_ :', '', 'BS_:', '', 'BU_: Vector__XXX', '']
    for d in definitions:
        frame_id = make_id(d.pgn, 0xFE, d.priority) | 0x80000000  # extended (bit 31)
        lines.append(f'BO_ {frame_id} {d.acronym}: {d.length} Vector__XXX')
        for s in d.signals:
            sign = '-' if s.codes == 'SIGNED' else '+'
            lines.append(f' SG_ {s.name} : {s.start_bit}|{s.length}@1{sign} '
                         f'({s.scale!r},{s.offset!r}) [{s.minimum!r}|{s.maximum!r}] '
                         f'"{s.unit}" Vector__XXX')
        lines.append('')
    return '\n'.join(lines) + '\n'


def make_frames(n, seed=1):
    """Return ``n`` frames with random valid values in every SPN."""
    rng = random.Random(seed)
    enc = J1939Encoder()
    defs = [d for d in STANDARD_PGNS if not d.multipacket]
    frames = []
    t = 1_700_000_000.0
    for _ in range(n):
        d = rng.choice(defs)
        values = {}
        for s in d.signals:
            lo, hi = s.raw_limits()
            values[s.spn] = rng.randint(lo, hi) * s.scale + s.offset
        sa = rng.choice(SOURCES.get(d.acronym, (0x00, 0x17, 0x1C)))
        prio = rng.choice((d.priority, 3, 6, 7))
        t += 0.0005
        frames.extend(enc.encode(d.pgn, values, sa, prio, t))
    return frames, defs


def best_of(repeat, fns):
    """
    Return the shortest wall time of each of ``fns`` over ``repeat`` rounds.

    The candidates take turns within each round, so that load from other processes on the
    machine affects all of them alike.
    """
    best = [float('inf')] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def check_same_values(reference, label, got):
    """Exit unless ``got`` (one {signal name: value} per frame) equals cantools' exactly."""
    if len(got) != len(reference):
        sys.exit(f'{label}: {len(got)} frames decoded, cantools {len(reference)}')
    for i, (want, have) in enumerate(zip(reference, got)):
        if want != have:
            sys.exit(f'{label}: frame {i} differs: ours {have}, cantools {want}')


def per_frame(values, n):
    """Return one {signal name: value} per frame from DecodedValues of frames 0..n-1 in order."""
    out = [{} for _ in range(n)]
    for i, v in values:
        out[i][v.name] = v.value
    return out


def columns_per_frame(batch, n):
    """Return one {signal name: value} per frame from a DecodedBatch's columns."""
    out = [{} for _ in range(n)]
    for c in batch.columns.values():
        for i, v in zip(c.index.tolist(), c.value.tolist()):
            out[i][c.name] = v
    return out


def main(argv=None):
    """Run the benchmark and print frames/s of each decoder and the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--frames', type=int, default=200000)
    ap.add_argument('--repeat', type=int, default=7)
    ap.add_argument('--no-bag', action='store_true', help='skip the bag replay part')
    args = ap.parse_args(argv)

    import cantools
    frames, defs = make_frames(args.frames)
    db = cantools.database.load_string(dbc_text(defs), 'dbc', frame_id_mask=MASK)
    pairs = [(f.arbitration_id, f.data) for f in frames]
    arrays = FrameArrays.from_frames(frames)
    n = len(frames)

    # Same work: every path gives every signal of every frame, equal to cantools' values.
    get_msg = db.get_message_by_frame_id
    reference = [get_msg(fid, force_extended_id=True).decode(data, decode_choices=False)
                 for fid, data in pairs]
    cache = {}
    for fid, _ in pairs:
        cache.setdefault(fid, get_msg(fid, force_extended_id=True))
    check_same_values(reference, 'cantools decode_simple',
                      [cache[fid].decode_simple(data, decode_choices=False)
                       for fid, data in pairs])
    n_values = sum(map(len, reference))
    one = J1939Decoder()
    check_same_values(reference, 'decode', per_frame(
        ((i, v) for i, f in enumerate(frames) for v in one.decode(f)), n))
    check_same_values(reference, 'decode_batch',
                      columns_per_frame(J1939Decoder().decode_batch(frames), n))
    check_same_values(reference, 'decode_arrays',
                      columns_per_frame(J1939Decoder().decode_arrays(arrays), n))
    feed = J1939Ingest().feed
    fed = [m for f in frames for m in feed(f)]
    if J1939Ingest().feed_arrays(arrays).to_list() != fed or not fed:
        sys.exit('feed_arrays differs from feed')

    dec, dec_batch, dec_arrays = J1939Decoder(), J1939Decoder(), J1939Decoder()
    ing, ing_arrays, ing_list = J1939Ingest(), J1939Ingest(), J1939Ingest()

    def run_decode():
        decode = dec.decode
        for f in frames:
            decode(f)

    def run_ingest():
        feed = ing.feed
        for f in frames:
            feed(f)

    def run_cantools():
        get = db.get_message_by_frame_id
        for fid, data in pairs:
            get(fid, force_extended_id=True).decode(data, decode_choices=False)

    def run_cantools_fast():
        msgs = {}
        get = db.get_message_by_frame_id
        for fid, data in pairs:
            msg = msgs.get(fid)
            if msg is None:
                msg = msgs[fid] = get(fid, force_extended_id=True)
            msg.decode_simple(data, decode_choices=False)

    rows = [('J1939Decoder.decode_arrays (columnar, bag replay)',
             lambda: dec_arrays.decode_arrays(arrays)),
            ('J1939Decoder.decode_batch (list of CanFrame)',
             lambda: dec_batch.decode_batch(frames)),
            ('J1939Decoder.decode (one frame at a time)', run_decode),
            ('J1939Ingest.feed_arrays (+ SI, columnar)', lambda: ing_arrays.feed_arrays(arrays)),
            ('J1939Ingest.feed_arrays().to_list() (+ objects)',
             lambda: ing_list.feed_arrays(arrays).to_list()),
            ('J1939Ingest.feed (+ SI, one frame at a time)', run_ingest),
            ('cantools get_message_by_frame_id(id).decode', run_cantools),
            ('cantools cached message.decode_simple (fastest)', run_cantools_fast)]
    times = best_of(args.repeat, [fn for _, fn in rows])

    print(f'python {platform.python_version()} on {platform.machine()}, cantools '
          f'{cantools.__version__}; {n} frames of {len(defs)} PGNs, {n_values} signal values '
          f'(every one checked equal to cantools), best of {args.repeat}')
    print(f'{"in memory":52s} {"frames/s":>12s}  {"us/frame":>8s}  {"/ct lookup":>10s}  '
          f'{"/ct fastest":>11s}')
    t_ct, t_fast = times[-2], times[-1]
    for (label, _), t in zip(rows, times):
        print(f'{label:52s} {n / t:12,.0f}  {1e6 * t / n:8.3f}  {t_ct / t:9.1f}x  '
              f'{t_fast / t:10.1f}x')
    print(f'headline: decode_arrays = {t_fast / times[0]:.1f}x the fastest cantools '
          f'({t_ct / times[0]:.1f}x cantools masked lookup + decode); one frame at a time '
          f'decode = {t_fast / times[2]:.1f}x')
    if not args.no_bag:
        bag_rows(frames, arrays, db, reference, max(3, args.repeat // 2))
    return 0


def bag_rows(frames, arrays, db, reference, repeat):
    """Time bag replay end to end (MCAP bag -> values) for both decoders."""
    from brake_monitor.sources.bag import BagFrameReader, write_bag
    n = len(frames)
    with tempfile.TemporaryDirectory(prefix='bench_decoder_') as tmp:
        bag = Path(tmp) / 'bag'
        write_bag(bag, frames, storage='mcap')
        read = list(BagFrameReader(bag).read_arrays())
        if FrameArrays.concatenate(read).to_frames() != list(BagFrameReader(bag)):
            sys.exit('read_arrays differs from iterating the bag')
        check_same_values(reference, 'bag read_arrays + decode_arrays', columns_per_frame(
            J1939Decoder().decode_arrays(FrameArrays.concatenate(read)), n))
        get = db.get_message_by_frame_id

        def ours_arrays():
            dec = J1939Decoder()
            for chunk in BagFrameReader(bag).read_arrays():
                dec.decode_arrays(chunk)

        def ours_ingest():
            ing = J1939Ingest()
            for chunk in BagFrameReader(bag).read_arrays():
                ing.feed_arrays(chunk)

        def ours_frames():
            feed = J1939Ingest().feed
            for f in BagFrameReader(bag):
                feed(f)

        def cantools_frames():
            msgs = {}
            for f in BagFrameReader(bag):
                msg = msgs.get(f.arbitration_id)
                if msg is None:
                    msg = msgs[f.arbitration_id] = get(f.arbitration_id, force_extended_id=True)
                msg.decode_simple(f.data, decode_choices=False)

        def read_only():
            for _ in BagFrameReader(bag).read_arrays():
                pass

        def iterate_only():
            for _ in BagFrameReader(bag):
                pass
        rows = [('read_arrays + decode_arrays', ours_arrays),
                ('read_arrays + feed_arrays (+ SI)', ours_ingest),
                ('iterate CanFrames + feed (+ SI, frame by frame)', ours_frames),
                ('iterate CanFrames + cantools decode_simple', cantools_frames),
                ('read_arrays only', read_only),
                ('iterate CanFrames only', iterate_only)]
        times = best_of(repeat, [fn for _, fn in rows])
    print(f'bag replay, MCAP bag of the same frames -> values (best of {repeat}; includes '
          f'opening the bag)')
    t_ct = times[3]
    for (label, _), t in zip(rows, times):
        print(f'{label:52s} {n / t:12,.0f}  {1e6 * t / n:8.3f}  {t_ct / t:9.1f}x vs cantools '
              f'bag row')


if __name__ == '__main__':
    sys.exit(main())
