# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: J1939 decoder frames/s against cantools decoding the same frames with a DBC.

Fair comparison, one process, one machine, same frames:

- the frames: ``--frames`` single-frame J1939 messages of the 13 single-frame groups of the
  signal table (EEC1, CCVS1, ETC2, ERC1, EBC1, EBC5, VP, VDS, AMB, CVW, VDHR, TCO1, TIRE1),
  encoded by our encoder from random in-range values, sent from several source addresses and
  priorities (as on a real truck); every SPN holds a valid value, so both decoders produce every
  signal value of every frame;
- the DBC: written from the same signal table (same start bits, lengths, scaling); cantools
  loads it with ``frame_id_mask=0x03FFFF00`` so that the PGN matches whatever the priority and
  source address (J1939: match on PGN, not the whole identifier);
- cantools: ``db.get_message_by_frame_id(frame_id, force_extended_id=True).decode(data,
  decode_choices=False)`` -> dict of all signals, scaled. (``db.decode_message`` would be the
  one-call API, but cantools 45 looks its identifier up without applying ``frame_id_mask``, so
  it raises KeyError for any source address but the DBC's; ``get_message_by_frame_id`` applies
  the mask.) Also timed: cantools with the message looked up once per identifier (a cache, as
  our decoder keeps one), i.e. ``message.decode`` alone;
- ours: ``J1939Decoder.decode(frame)`` -> a DecodedValue per valid SPN, with the
  not-available / error / range checks and the per-SPN counters cantools does not do.
  ``J1939Ingest.feed`` adds the SI measurement layer (source selection), timed separately;
- each timing is the best of ``--repeat`` rounds; in each round every candidate runs once,
  in turn, so that other load on the machine affects all alike.

Usage: ``python benchmarks/bench_decoder.py [--frames 50000] [--repeat 5]``.
"""

import argparse
import platform
import random
import sys
import time

from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import J1939Encoder
from brake_monitor.j1939.measurements import J1939Ingest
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
    t = 0.0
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


def main(argv=None):
    """Run the benchmark and print frames/s of each decoder and the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--frames', type=int, default=50000)
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)

    import cantools
    frames, defs = make_frames(args.frames)
    db = cantools.database.load_string(dbc_text(defs), 'dbc', frame_id_mask=MASK)
    pairs = [(f.arbitration_id, f.data) for f in frames]
    n = len(frames)

    # Same work check: both decode every signal of every frame to the same values.
    ours = J1939Decoder()
    n_signals_ours = sum(len(ours.decode(f)) for f in frames)
    n_signals_ct = 0
    check = J1939Decoder()
    get_msg = db.get_message_by_frame_id
    for f, (fid, data) in zip(frames, pairs):
        ct = get_msg(fid, force_extended_id=True).decode(data, decode_choices=False)
        n_signals_ct += len(ct)
        for v in check.decode(f):
            if abs(ct[v.name] - v.value) > 1e-6 * max(1.0, abs(v.value)):
                sys.exit(f'mismatch {v} cantools {ct[v.name]}')

    dec = J1939Decoder()
    ing = J1939Ingest()

    def run_ours():
        decode = dec.decode
        for f in frames:
            decode(f)

    def run_batch():
        dec.decode_batch(frames)

    def run_ingest():
        feed = ing.feed
        for f in frames:
            feed(f)

    def run_cantools():
        get_msg = db.get_message_by_frame_id
        for fid, data in pairs:
            get_msg(fid, force_extended_id=True).decode(data, decode_choices=False)

    def run_cantools_direct():
        cache = {}
        get_msg = db.get_message_by_frame_id
        for fid, data in pairs:
            msg = cache.get(fid)
            if msg is None:
                msg = cache[fid] = get_msg(fid, force_extended_id=True)
            msg.decode(data, decode_choices=False)

    t_ours, t_batch, t_ingest, t_ct, t_ct_direct = best_of(
        args.repeat, (run_ours, run_batch, run_ingest, run_cantools, run_cantools_direct))

    print(f'python {platform.python_version()} on {platform.machine()}, cantools '
          f'{cantools.__version__}; {n} frames of {len(defs)} PGNs, '
          f'{n_signals_ours} signal values (cantools: {n_signals_ct}), best of '
          f'{args.repeat}')
    rows = [('brake_monitor J1939Decoder.decode', t_ours),
            ('brake_monitor J1939Decoder.decode_batch (numpy)', t_batch),
            ('brake_monitor J1939Ingest.feed (+ SI measurements)', t_ingest),
            ('cantools get_message_by_frame_id(id).decode', t_ct),
            ('cantools message.decode (message cached per id)', t_ct_direct)]
    for label, t in rows:
        print(f'{label:52s} {n / t:12,.0f} frames/s  {1e6 * t / n:6.2f} us/frame')
    print(f'ratio decoder / cantools (masked lookup + decode): {t_ct / t_ours:.1f}x')
    print(f'ratio decoder / cantools message.decode only: {t_ct_direct / t_ours:.1f}x')
    print(f'ratio decode_batch / cantools (masked lookup + decode): {t_ct / t_batch:.1f}x')
    print(f'ratio decode_batch / cantools message.decode only: {t_ct_direct / t_batch:.1f}x')
    print(f'ratio ingest  / cantools (masked lookup + decode): {t_ct / t_ingest:.1f}x')
    return 0


if __name__ == '__main__':
    sys.exit(main())
