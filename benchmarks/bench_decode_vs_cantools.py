# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark (issue 11): ``brake-monitor decode`` of a candump log against a cantools script.

Both run as whole processes (interpreter start, imports, reading, decoding, output), on the
same ``--frames`` candump ``-l`` log:

- the log: the 13 single-frame J1939 groups of the signal table (EEC1, CCVS1, ETC2, ERC1,
  EBC1, EBC5, VP, VDS, AMB, CVW, VDHR, TCO1, TIRE1), encoded by our encoder from random
  in-range values (``bench_decoder.make_frames``: a pool of ``--pool`` frames from several
  source addresses and priorities, repeated with fresh time stamps, one frame per 0.5 ms);
- the DBC: written from the same signal table (``bench_decoder.dbc_text``: same start bits,
  lengths, scaling), loaded by cantools with ``frame_id_mask=0x03FFFF00`` (match on the PGN,
  whatever the priority and source address);
- the cantools script (this file's ``cantools`` sub-command): reads the log line by line,
  parses ``(time) channel ID#DATA`` with ``str.split`` / ``int`` / ``bytes.fromhex``, looks
  each identifier's message up once (a cache, as our decoder keeps one) and decodes the
  payload with ``message.decode(data, decode_choices=False)``; in summary mode it counts the
  values per signal, in CSV mode it writes the rows ``brake-monitor decode --csv`` writes
  (same columns, same number formats);
- ours: ``brake-monitor decode LOG`` (the summary) and ``brake-monitor decode LOG --csv OUT``.

The CSV files of both are compared byte for byte before the times are printed; the two tools
run alternately ``--repeat`` times each; printed: the best wall and best CPU time of each,
their ratios, the spread (min .. max) of every figure and of the CPU ratio of paired runs, the
load average before each mode (other work on the machine inflates both), and each process's
peak RSS. Target (issue 11): ours >= 5x faster, 1,000,000 frames.

Usage: ``python benchmarks/bench_decode_vs_cantools.py [--frames 1000000] [--repeat 2]
[--pool 100000] [--keep DIR]``.
"""

import argparse
import csv
import os
from pathlib import Path
import platform
import subprocess
import sys
import tempfile
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_decoder import dbc_text, make_frames, MASK  # noqa: E402,I100

from brake_monitor.j1939.signals import pgn_of  # noqa: E402,I100,I202


def write_log(path, n, pool):
    """Write ``n`` candump -l lines cycling through ``pool`` encoded frames; return defs."""
    frames, defs = make_frames(min(n, pool))
    texts = [f'{f.arbitration_id:08X}#{f.data.hex().upper()}' for f in frames]
    t0 = 1_700_000_000.0
    with open(path, 'w', encoding='ascii') as out:
        step = 100_000
        for start in range(0, n, step):
            out.write(''.join(
                f'({t0 + i * 0.0005:.6f}) can0 {texts[i % len(texts)]}\n'
                for i in range(start, min(start + step, n))))
    return defs


def cantools_main(log, dbc, csv_out):
    """Run the reference script: line-by-line parsing, cantools decoding, counts or CSV rows."""
    import cantools
    db = cantools.database.load_file(dbc, frame_id_mask=MASK)
    spn_of, unit_of = {}, {}
    for msg in db.messages:
        for sig in msg.signals:
            spn_of[sig.name] = sig.comment or ''
            unit_of[sig.name] = sig.unit or ''
    get = db.get_message_by_frame_id
    messages = {}
    counts = {}
    out = writer = None
    if csv_out:
        out = open(csv_out, 'w', newline='', encoding='utf-8')
        writer = csv.writer(out, lineterminator='\n')
        writer.writerow(('timestamp', 'pgn', 'source_address', 'spn', 'name', 'value',
                         'unit'))
    with open(log, encoding='utf-8') as f:
        for line in f:
            stamp, _, frame = line.split()
            cid_text, _, data_text = frame.partition('#')
            cid = int(cid_text, 16)
            msg = messages.get(cid)
            if msg is None:
                try:
                    msg = messages[cid] = get(cid, force_extended_id=True)
                except KeyError:
                    continue
            values = msg.decode(bytes.fromhex(data_text), decode_choices=False)
            if writer is None:
                for name in values:
                    counts[name] = counts.get(name, 0) + 1
                continue
            ts = float(stamp[1:-1])
            pgn, sa, _, _ = pgn_of(cid)
            for name, value in values.items():
                writer.writerow((f'{ts:.6f}', pgn, sa, spn_of[name], name,
                                 format(value, '.12g'), unit_of[name]))
    if out is not None:
        out.close()
    else:
        print(f'decoded values: {sum(counts.values())}')


def dbc_with_spns(defs):
    """Return the DBC text with each signal's SPN as its comment (for the CSV column)."""
    text = dbc_text(defs)
    comments = []
    for d in defs:
        from brake_monitor.j1939.signals import make_id
        frame_id = make_id(d.pgn, 0xFE, d.priority) | 0x80000000
        for s in d.signals:
            comments.append(f'CM_ SG_ {frame_id} {s.name} "{s.spn}";')
    return text + '\n'.join(comments) + '\n'


#: The processes' environment: bytecode caching on (as an installed package has its .pyc
#: files), whatever this shell says; the first, untimed runs write the caches.
ENV = {k: v for k, v in os.environ.items() if k != 'PYTHONDONTWRITEBYTECODE'}


#: Runs ``argv[1:]`` and prints its peak RSS in kB. A child's ``ru_maxrss`` starts from its
#: parent's high-water mark at fork (Linux keeps it across exec), so the measured process is
#: started by this small interpreter rather than by the benchmark, which holds the frames.
RSS_WRAPPER = ('import os, subprocess, sys\n'
               'p = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, '
               'stderr=subprocess.DEVNULL)\n'
               '_, status, usage = os.wait4(p.pid, 0)\n'
               'print(usage.ru_maxrss if os.waitstatus_to_exitcode(status) == 0 else -1)\n')


def peak_rss_mb(cmd):
    """Return the peak RSS (MB) of one run of ``cmd`` (its own high-water mark)."""
    out = subprocess.run([sys.executable, '-c', RSS_WRAPPER] + [str(c) for c in cmd],
                         capture_output=True, text=True, env=ENV, check=True).stdout
    return int(out) / 1024


def timed(cmd, repeat):
    """
    Return the wall times and CPU times (user + sys) of ``repeat`` runs of ``cmd`` (lists).

    The CPU time is the child process's own (``os.wait4``); it grows less with other load
    on the machine than wall time does. Exits on a failed run.
    """
    walls, cpus = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        with tempfile.TemporaryFile() as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=ENV)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            elapsed = time.perf_counter() - t0
            if proc.returncode != 0:
                err.seek(0)
                sys.exit(f'{" ".join(map(str, cmd))}: exit {proc.returncode}\n'
                         f'{err.read().decode(errors="replace")}')
        cpus.append(usage.ru_utime + usage.ru_stime)
        walls.append(elapsed)
    return walls, cpus


def load_average():
    """Return the 1-minute load average and the number of CPUs, as text."""
    try:
        return f'load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs'
    except OSError:
        return 'load average unknown'


def spread(values):
    """Return ``min .. max`` of ``values`` as text."""
    return f'{min(values):.2f} .. {max(values):.2f}'


def main(argv=None):
    """Write the log and the DBC, time both tools in both modes, print times and ratios."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    sub = ap.add_subparsers(dest='mode')
    worker = sub.add_parser('cantools', help='the reference script (run by the benchmark)')
    worker.add_argument('log')
    worker.add_argument('dbc')
    worker.add_argument('--csv')
    ap.add_argument('--frames', type=int, default=1_000_000)
    ap.add_argument('--pool', type=int, default=100_000)
    ap.add_argument('--repeat', type=int, default=2)
    ap.add_argument('--keep', metavar='DIR', help='write the log, DBC and CSVs here')
    args = ap.parse_args(argv)
    if args.mode == 'cantools':
        cantools_main(args.log, args.dbc, args.csv)
        return
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(args.keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        log, dbc = work / 'bench.log', work / 'bench.dbc'
        t0 = time.perf_counter()
        defs = write_log(log, args.frames, args.pool)
        dbc.write_text(dbc_with_spns(defs), encoding='ascii')
        print(f'log: {args.frames} frames, {log.stat().st_size / 1e6:.1f} MB, written in '
              f'{time.perf_counter() - t0:.1f} s ({platform.python_version()}, '
              f'{platform.machine()})')
        ours = [sys.executable, '-m', 'brake_monitor.cli', 'decode', str(log)]
        theirs = [sys.executable, __file__, 'cantools', str(log), str(dbc)]
        ours_csv, theirs_csv = work / 'ours.csv', work / 'cantools.csv'
        subprocess.run(ours + ['--csv', str(ours_csv)], check=True, stderr=subprocess.DEVNULL,
                       env=ENV)
        subprocess.run(theirs + ['--csv', str(theirs_csv)], check=True, env=ENV)
        if ours_csv.read_bytes() != theirs_csv.read_bytes():
            sys.exit(f'CSV differs: {ours_csv} vs {theirs_csv}')
        rows = sum(1 for _ in open(ours_csv, encoding='utf-8')) - 1
        print(f'CSV outputs identical: {rows} values')
        for label, extra in (('summary', []), ('CSV', ['--csv', str(work / 'timed.csv')])):
            print(f'{label}: {load_average()}')
            # alternate the two tools, so that a burst of load elsewhere hits both alike
            walls_o, cpus_o, walls_t, cpus_t = [], [], [], []
            for _ in range(args.repeat):
                w, c = timed(ours + extra, 1)
                walls_o += w
                cpus_o += c
                w, c = timed(theirs + extra, 1)
                walls_t += w
                cpus_t += c
            mb_ours, mb_theirs = peak_rss_mb(ours + extra), peak_rss_mb(theirs + extra)
            t_ours, cpu_ours, t_theirs, cpu_theirs = (min(walls_o), min(cpus_o), min(walls_t),
                                                      min(cpus_t))
            print(f'{label:>8}: brake-monitor decode {t_ours:6.2f} s '
                  f'({args.frames / t_ours / 1e3:4.0f} kframes/s, CPU {cpu_ours:5.2f} s, '
                  f'peak RSS {mb_ours:4.0f} MB), '
                  f'cantools script {t_theirs:6.2f} s ({args.frames / t_theirs / 1e3:4.0f} '
                  f'kframes/s, CPU {cpu_theirs:5.2f} s, peak RSS {mb_theirs:4.0f} MB): '
                  f'{t_theirs / t_ours:.1f}x wall, {cpu_theirs / cpu_ours:.1f}x CPU '
                  '(best of each; target >= 5x)')
            ratios = [t / o for t, o in zip(cpus_t, cpus_o)]
            print(f'{"":>8}  spread over {args.repeat} runs: ours CPU {spread(cpus_o)} s, wall '
                  f'{spread(walls_o)} s; cantools CPU {spread(cpus_t)} s, wall '
                  f'{spread(walls_t)} s; CPU ratio of paired runs {spread(ratios)}x')
        print(f'end: {load_average()}')


if __name__ == '__main__':
    main()
