# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark (issue 8): fuzzed recordings through ``brake-monitor replay``; nothing may stop it.

A fault-free drive is simulated with the real simulator (``brake-monitor simulate --format
candump --duration N --out ok.log --truth-csv truth.csv --quiet`` and the same drive as an
MCAP bag ``--out ok.mcap``) and replayed once through the real command line. Then, for each
fault class, ``--cases-per-class`` seeded random cases (``--seed``) edit the candump lines or
the bag bytes, and each is replayed as its own process (``python -m brake_monitor.cli replay
FILE --csv OUT --out OUT.mcap``, ``--jobs`` at a time), so a crash shows as a traceback on
stderr and an exit status. Fault classes:

- ``values``: random raw values of random signals, or random payload bytes, in random
  CCVS1/EEC1/ETC2/AMB/CVW/EBC1 frames (J1939-71 bit positions from the signal table);
- ``implausible``: the issue's list: 0 kPa pressure (SPN 108), 1,735 deg C ambient (SPN 171),
  -273 deg C thermocouple, 10 kg / 642 t combination weight (SPN 1760), 251 km/h for 10 s
  (SPN 84);
- ``time``: NaN, inf, 1e300 and negative stamps, a CCVS1 frame a day late, a clock step back
  of 1 h, a 10-minute gap, the log reversed, neighbours swapped;
- ``frames``: 9-byte classic lines, CAN FD ``##`` lines, an over-long line, garbage lines;
- ``files``: the MCAP truncated at a random offset, bit flips in it, garbage renamed to
  .mcap/.db3/.log/.asc/.blf/.trc/.csv/.mf4.

Each case is classified: traceback (stderr holds 'Traceback'), value abort (exit 1 on a file
whose only damage is a signal value: classes ``values`` and ``implausible``), partial output
left (exit != 0 and an output or a ``.partial`` file exists), non-finite estimate (a
non-finite or empty drum, grade or distance cell in the CSV), the exit status (0 clean,
3 completed with data problems, 1 refused with one line) and the drum-estimate error against
the fault-free run (group means over the time steps both CSVs have; RMS and worst, K).

Usage: ``python benchmarks/bench_fuzz.py [--duration 60] [--cases-per-class 9] [--seed 1]
[--jobs 2] [--quick] [--keep DIR]``.
"""

import argparse
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
import csv
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import random
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Callable, Optional

from brake_monitor.j1939.signals import SignalTable

GROUPS = ('steer', 'drive', 'trailer')
#: CSV columns that must be finite in every row (drum estimates, grade, distance)
FINITE_COLUMNS = (('distance_m', 'grade', 'grade_std')
                  + tuple(f'drum_{g}_{k}' for g in GROUPS
                          for k in ('c', 'std_c', 'predicted_c', 'predicted_std_c')))
#: classes whose files differ from the fault-free one in signal values only
VALUE_CLASSES = ('values', 'implausible')
#: CAN ids (candump) of the groups the ``values`` class damages: CCVS1 (both senders), EEC1,
#: ETC2, AMB, CVW, EBC1
VALUE_IDS = ('18FEF100', '18FEF121', '0CF00400', '18F00503', '18FEF500', '18FE700B',
             '18F0010B')
GARBAGE_SUFFIXES = ('.mcap', '.db3', '.log', '.asc', '.blf', '.trc', '.csv', '.mf4')
CASE_TIMEOUT_S = 300.0
_TABLE = SignalTable()


# --- candump lines --------------------------------------------------------------------------

def split_line(line: str) -> tuple[str, str, str]:
    """Return (stamp, CAN id, payload hex) of a candump -l line ``(t) can0 ID#DATA``."""
    stamp, rest = line[1:].split(')', 1)
    can_id, data = rest.split()[1].split('#', 1)
    return stamp, can_id, data


def join_line(stamp: str, can_id: str, data: str) -> str:
    """Return the candump -l line of (stamp, CAN id, payload hex)."""
    return f'({stamp}) can0 {can_id}#{data}\n'


def set_bits(payload: bytes, start_bit: int, length: int, raw: int) -> bytes:
    """Write ``raw`` into ``length`` bits from ``start_bit`` (J1939 byte order, little end)."""
    v = int.from_bytes(payload, 'little')
    mask = (1 << length) - 1
    v = (v & ~(mask << start_bit)) | ((raw & mask) << start_bit)
    return v.to_bytes(len(payload), 'little')


def signals_of(can_id: str):
    """Return the signal-table signals of the group a (PDU2) CAN id carries."""
    i = int(can_id, 16)
    return _TABLE.find((i >> 8) & 0x3FFFF, i & 0xFF).signals


def raw_of(can_id: str, name: str, value: float) -> tuple[int, int, int]:
    """Return (start bit, length, raw) of ``value`` (SPN unit) of signal ``name``."""
    s = next(s for s in signals_of(can_id) if s.name == name)
    return s.start_bit, s.length, round((value - s.offset) / s.scale)


def edit_frames(lines: list[str], rows: list[int],
                edit: Callable[[bytes], bytes]) -> list[str]:
    """Return ``lines`` with ``edit`` applied to the payloads of lines ``rows``."""
    out = list(lines)
    for i in rows:
        stamp, can_id, data = split_line(out[i])
        out[i] = join_line(stamp, can_id, edit(bytes.fromhex(data)).hex().upper())
    return out


def rows_of(lines: list[str], can_id: str) -> list[int]:
    """Return the indices of the lines of ``can_id``."""
    return [i for i, line in enumerate(lines) if f' {can_id}#' in line]


def stamp_of(line: str) -> float:
    """Return the time stamp (s) of a candump line."""
    return float(split_line(line)[0])


def with_stamp(line: str, stamp: str) -> str:
    """Return ``line`` with its stamp text replaced by ``stamp``."""
    return f'({stamp}){line[line.index(")") + 1:]}'


def shift_from(lines: list[str], first: int, dt: float) -> list[str]:
    """Return ``lines`` with the stamps of lines ``first``.. moved by ``dt`` seconds."""
    return lines[:first] + [with_stamp(x, f'{stamp_of(x) + dt:.6f}') for x in lines[first:]]


# --- fault classes: each returns (description, file bytes, suffix) --------------------------

def fault_values(rng: random.Random, lines: list[str], kind: int):
    """Write random raw values of one signal, or random payload bytes, in frames of a group."""
    can_id = VALUE_IDS[kind % len(VALUE_IDS)]
    rows = rng.sample(rows_of(lines, can_id), rng.randint(1, min(20, len(rows_of(lines, can_id)))))
    if rng.random() < 0.5:
        s = rng.choice(signals_of(can_id))

        def edit(p):
            return set_bits(p, s.start_bit, s.length, rng.randrange(1 << s.length))
        what = f'random raw {s.name}'
    else:
        def edit(p):
            b = bytearray(p)
            b[rng.randrange(len(b))] = rng.randrange(256)
            return bytes(b)
        what = 'a random payload byte'
    return f'{what} in {len(rows)} frames {can_id}', edit_frames(lines, rows, edit), '.log'


def _implausible_frames(rng, lines, can_id, name, value, every=False):
    start, length, raw = raw_of(can_id, name, value)
    rows = rows_of(lines, can_id)
    if not every:
        rows = rng.sample(rows, rng.randint(1, len(rows)))
    return len(rows), edit_frames(lines, rows, lambda p: set_bits(p, start, length, raw))


def fault_implausible(rng: random.Random, lines: list[str], kind: int):
    """Write one of the issue's implausible values in random frames of its group."""
    k = kind % 6
    if k == 0:
        n, out = _implausible_frames(rng, lines, '18FEF500', 'barometric_pressure', 0.0)
        return f'0 kPa pressure in {n} AMB frames', out, '.log'
    if k == 1:
        n, out = _implausible_frames(rng, lines, '18FEF500', 'ambient_air_temperature',
                                     1734.96875)
        return f'1,735 deg C ambient in {n} AMB frames', out, '.log'
    if k == 2:  # raw 0 of the steer thermocouple: -273 deg C, an open sensor
        rows = rows_of(lines, '18FF1080')
        rows = rng.sample(rows, rng.randint(1, len(rows)))
        out = edit_frames(lines, rows, lambda p: set_bits(p, 0, 16, 0))
        return f'-273 deg C thermocouple in {len(rows)} frames', out, '.log'
    if k in (3, 4):
        mass = 10.0 if k == 3 else 642550.0
        n, out = _implausible_frames(rng, lines, '18FE700B',
                                     'gross_combination_vehicle_weight', mass)
        return f'{mass:g} kg combination weight in {n} CVW frames', out, '.log'
    start, length, raw = raw_of('18FEF100', 'wheel_based_vehicle_speed', 250.99)
    t0, t_end = stamp_of(lines[0]), stamp_of(lines[-1])
    t_from = rng.uniform(t0, max(t0, t_end - 10.0))
    rows = [i for i in rows_of(lines, '18FEF100') + rows_of(lines, '18FEF121')
            if t_from <= stamp_of(lines[i]) < t_from + 10.0]
    out = edit_frames(lines, rows, lambda p: set_bits(p, start, length, raw))
    return f'251 km/h for 10 s from {t_from - t0:.1f} s ({len(rows)} CCVS1)', out, '.log'


def fault_time(rng: random.Random, lines: list[str], kind: int):
    """Make one time-stamp fault of a logger (non-finite, absurd, steps, gaps, order)."""
    k = kind % 9
    i = rng.randrange(len(lines))
    at = f'line {i + 1}'
    if k < 4:
        stamp = ('nan', 'inf', '1e300', f'-{stamp_of(lines[i]):.6f}')[k]
        out = list(lines)
        out[i] = with_stamp(out[i], stamp)
        return f'stamp ({stamp}) at {at}', out, '.log'
    if k == 4:
        j = rng.choice(rows_of(lines, '18FEF100'))
        out = list(lines)
        out[j] = with_stamp(out[j], f'{stamp_of(out[j]) + 86400.0:.6f}')
        return f'a CCVS1 frame a day late at line {j + 1}', out, '.log'
    if k == 5:
        return f'clock step back 1 h from {at}', shift_from(lines, i, -3600.0), '.log'
    if k == 6:
        return f'10-minute gap from {at}', shift_from(lines, i, 600.0), '.log'
    if k == 7:
        return 'the log reversed', lines[::-1], '.log'
    out = list(lines)
    n = rng.randint(1, 200)
    for _ in range(n):
        j = rng.randrange(len(out) - 1)
        out[j], out[j + 1] = out[j + 1], out[j]
    return f'{n} neighbours swapped', out, '.log'


def fault_frames(rng: random.Random, lines: list[str], kind: int):
    """Insert lines that are no classic J1939 frame at random places."""
    k = kind % 4
    out = list(lines)
    n = rng.randint(1, 50) if k != 2 else 1
    for _ in range(n):
        i = rng.randrange(len(out))
        stamp, can_id, data = split_line(out[i])
        if k == 0:
            line = join_line(stamp, can_id, data + f'{rng.randrange(256):02X}')
        elif k == 1:
            fd = ''.join(f'{rng.randrange(256):02X}' for _ in range(rng.choice((12, 16, 64))))
            line = join_line(stamp, can_id, '#' + str(rng.randrange(16)) + fd)
        elif k == 2:
            line = join_line(stamp, can_id, 'A5' * rng.randint(1 << 19, 1 << 21))
        else:
            raw = bytes(rng.randrange(256) for _ in range(rng.randint(1, 200)))
            line = raw.replace(b'\n', b' ').decode('latin-1') + '\n'
        out.insert(i, line)
    what = ('9-byte classic', 'CAN FD ##', 'over-long (1-4 MiB)', 'garbage')[k]
    return f'{n} {what} lines', out, '.log'


def fault_files(rng: random.Random, bag: bytes, kind: int):
    """Damage the MCAP file (truncate it, flip bits) or write garbage under a recording's name."""
    k = kind % 3
    if k == 0:
        cut = rng.randrange(1, len(bag))
        return f'MCAP truncated at byte {cut} of {len(bag)}', bag[:cut], '.mcap'
    if k == 1:
        b = bytearray(bag)
        n = rng.randint(1, 16)
        for _ in range(n):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return f'{n} bit flips in the MCAP', bytes(b), '.mcap'
    suffix = GARBAGE_SUFFIXES[(kind // 3) % len(GARBAGE_SUFFIXES)]
    size = rng.choice((0, 1, 16, 4096, 65536))
    return (f'{size} bytes of garbage as {suffix}', bytes(rng.randrange(256) for _ in range(size)),
            suffix)


#: class name -> (fault function, its input: 'log' lines or 'bag' bytes)
CLASSES = {
    'values': (fault_values, 'log'),
    'implausible': (fault_implausible, 'log'),
    'time': (fault_time, 'log'),
    'frames': (fault_frames, 'log'),
    'files': (fault_files, 'bag'),
}


# --- running and classifying ----------------------------------------------------------------

@dataclass
class Case:
    """One fuzzed file, its replay and what came of it."""

    fault_class: str
    index: int
    description: str
    path: Path
    reference: str  # 'log' or 'bag': the fault-free run to compare with
    status: Optional[int] = None
    stderr: str = ''
    traceback: bool = False
    partial: bool = False
    non_finite: bool = False
    errors: dict = field(default_factory=dict)  # group -> list of drum errors (K)
    steps: int = 0  # time steps compared with the fault-free run
    reference_steps: int = 0  # time steps of the fault-free run

    @property
    def value_abort(self) -> bool:
        """Exit 1 on a file whose only damage is a signal value."""
        return self.fault_class in VALUE_CLASSES and self.status == 1

    @property
    def csv(self) -> Path:
        """Return the CSV this case's replay writes."""
        return self.path.with_name('out.csv')

    @property
    def mcap(self) -> Path:
        """Return the MCAP this case's replay writes."""
        return self.path.with_name('out.mcap')


def cli_command(*args: str) -> list[str]:
    """Return the command line of ``python -m brake_monitor.cli ARGS``."""
    return [sys.executable, '-m', 'brake_monitor.cli', *args]


def simulate(folder: Path, duration_s: float) -> tuple[Path, Path]:
    """Simulate the fault-free drive: return (candump log, MCAP bag)."""
    log, bag = folder / 'ok.log', folder / 'ok.mcap'
    for args in (['--format', 'candump', '--out', str(log), '--truth-csv',
                  str(folder / 'truth.csv')], ['--out', str(bag)]):
        r = subprocess.run(cli_command('simulate', '--duration', f'{duration_s:g}', '--quiet',
                                       *args), capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f'brake-monitor simulate failed ({r.returncode}): {r.stderr}')
    return log, bag


def replay(path: Path, csv_path: Path, mcap_path: Path) -> subprocess.CompletedProcess:
    """Replay ``path`` through the real command line into ``csv_path`` and ``mcap_path``."""
    return subprocess.run(cli_command('replay', str(path), '--csv', str(csv_path), '--out',
                                      str(mcap_path), '--quiet', '--progress', 'never'),
                          capture_output=True, text=True, errors='replace',
                          timeout=CASE_TIMEOUT_S)


def read_rows(csv_path: Path) -> list[dict]:
    """Return the rows of a replay CSV."""
    with open(csv_path, newline='') as f:
        return list(csv.DictReader(f))


def finite(cell: Optional[str]) -> bool:
    """Whether a CSV cell holds a finite number."""
    try:
        return math.isfinite(float(cell))
    except (TypeError, ValueError):
        return False


def drum_means(rows: list[dict]) -> dict:
    """Return {time step (ms): {group: drum estimate (deg C)}} of replay rows."""
    out = {}
    for r in rows:
        if finite(r.get('time_s')):
            out[round(float(r['time_s']) * 1000.0)] = {
                g: float(r[f'drum_{g}_c']) for g in GROUPS if finite(r.get(f'drum_{g}_c'))}
    return out


def drum_errors(rows: list[dict], reference: dict) -> dict:
    """Return {group: [drum error (K) at each time step both runs have]}."""
    errors: dict = {g: [] for g in GROUPS}
    for step, drums in drum_means(rows).items():
        ref = reference.get(step)
        if ref is not None:
            for g in GROUPS:
                if g in drums and g in ref:
                    errors[g].append(drums[g] - ref[g])
    return errors


def partial_left(case: Case) -> bool:
    """Whether an output or a ``.partial`` file is left in the case's folder."""
    names = [p.name for p in case.path.parent.iterdir()]
    return (case.csv.exists() or case.mcap.exists()
            or any('.partial' in n for n in names))


def run_case(case: Case, references: dict) -> Case:
    """Replay one case and classify its outcome."""
    try:
        r = replay(case.path, case.csv, case.mcap)
        case.status, case.stderr = r.returncode, r.stderr
    except subprocess.TimeoutExpired as e:
        case.status, case.stderr = 'timeout', str(e.stderr or '')
    case.traceback = 'Traceback' in case.stderr
    case.reference_steps = len(references[case.reference])
    case.partial = case.status != 0 and case.status != 3 and partial_left(case)
    if case.status != 0 and case.status != 3 and not case.partial:
        return case
    if case.csv.exists():
        rows = read_rows(case.csv)
        case.non_finite = any(not finite(r.get(c)) for r in rows for c in FINITE_COLUMNS)
        case.errors = drum_errors(rows, references[case.reference])
        case.steps = max(len(e) for e in case.errors.values())
    return case


def make_cases(folder: Path, log: Path, bag: Path, per_class: int, seed: int,
               classes: tuple = tuple(CLASSES)) -> list[Case]:
    """Write ``per_class`` seeded random files of each fault class under ``folder``."""
    lines = log.read_text().splitlines(keepends=True)
    bag_bytes = bag.read_bytes()
    cases = []
    for c, name in enumerate(classes):
        fault, source = CLASSES[name]
        rng = random.Random(seed * 1000 + c)
        first_kind = rng.randrange(100)
        for i in range(per_class):
            description, content, suffix = fault(rng, lines if source == 'log' else bag_bytes,
                                                 first_kind + i)
            case_dir = folder / name / str(i)
            case_dir.mkdir(parents=True)
            path = case_dir / f'input{suffix}'
            if isinstance(content, list):
                content = ''.join(content).encode('latin-1')
            path.write_bytes(content)
            cases.append(Case(name, i, description, path, source))
    return cases


def run_all(cases: list[Case], references: dict, jobs: int) -> list[Case]:
    """Replay every case, ``jobs`` at a time."""
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        return list(pool.map(lambda c: run_case(c, references), cases))


def fault_free(folder: Path, path: Path) -> dict:
    """Replay a fault-free file; return its drum estimates per time step."""
    out = folder / f'ok_{path.suffix[1:]}'
    out.mkdir()
    r = replay(path, out / 'out.csv', out / 'out.mcap')
    if r.returncode != 0:
        raise SystemExit(f'fault-free replay of {path} failed ({r.returncode}): {r.stderr}')
    return drum_means(read_rows(out / 'out.csv'))


def fuzz(folder: Path, duration_s: float, per_class: int, seed: int, jobs: int,
         classes: tuple = tuple(CLASSES)) -> list[Case]:
    """Simulate, replay fault-free, then make and replay the fuzzed cases (the machinery)."""
    log, bag = simulate(folder, duration_s)
    references = {'log': fault_free(folder, log), 'bag': fault_free(folder, bag)}
    cases = make_cases(folder, log, bag, per_class, seed, classes)
    return run_all(cases, references, jobs)


# --- report ---------------------------------------------------------------------------------

def rms_worst(values: list[float]) -> str:
    """Return 'RMS/worst' (K) of errors, or '-' without any."""
    if not values:
        return '-'
    rms = math.sqrt(sum(v * v for v in values) / len(values))
    return f'{rms:.2f}/{max(abs(v) for v in values):.2f}'


def summary_table(cases: list[Case]) -> list[str]:
    """Return the table lines: one per fault class and a total."""
    head = (f'{"class":<12} {"cases":>5} {"tracebacks":>10} {"value aborts":>12} '
            f'{"partial":>7} {"non-finite":>10}  {"exit codes":<18} {"steps":>5}'
            + ''.join(f' {g + " RMS/worst K":>22}' for g in GROUPS))
    lines = [head, '-' * len(head)]
    names = list(dict.fromkeys(c.fault_class for c in cases)) + ['all']
    for name in names:
        group = [c for c in cases if name in ('all', c.fault_class)]
        exits = Counter(c.status for c in group)
        codes = ' '.join(f'{k}:{v}' for k, v in sorted(exits.items(), key=lambda kv: str(kv[0])))
        steps = sum(c.steps for c in group) / max(1, sum(c.reference_steps for c in group))
        errs = ''.join(f' {rms_worst([e for c in group for e in c.errors.get(g, [])]):>22}'
                       for g in GROUPS)
        lines.append(f'{name:<12} {len(group):>5} {sum(c.traceback for c in group):>10} '
                     f'{sum(c.value_abort for c in group):>12} {sum(c.partial for c in group):>7} '
                     f'{sum(c.non_finite for c in group):>10}  {codes:<18} {steps:>5.0%}{errs}')
    return lines


def problems(cases: list[Case]) -> list[Case]:
    """Return the cases that break the property: traceback, value abort, partial, non-finite."""
    return [c for c in cases if c.traceback or c.value_abort or c.partial or c.non_finite
            or c.status not in (0, 1, 3)]


def problem_lines(cases: list[Case]) -> list[str]:
    """Return one line per problem case: its fault, exit status and last stderr line."""
    out = []
    for c in problems(cases):
        last = c.stderr.strip().splitlines()[-1:] or ['']
        out.append(f'PROBLEM {c.fault_class}[{c.index}] {c.description}: exit {c.status}, '
                   f'{last[0]}')
    return out


def main():
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=60.0, help='drive length (s)')
    parser.add_argument('--cases-per-class', type=int, default=9, help='K cases per class')
    parser.add_argument('--seed', type=int, default=1, help='random seed')
    parser.add_argument('--jobs', type=int, default=2, help='replays run in parallel')
    parser.add_argument('--quick', action='store_true', help='2 cases per class')
    parser.add_argument('--keep', metavar='DIR', help='write the cases here and keep them')
    parser.add_argument('--verbose', action='store_true', help='one line per case')
    args = parser.parse_args()
    per_class = 2 if args.quick else args.cases_per_class
    folder = Path(args.keep or tempfile.mkdtemp(prefix='brake_monitor_fuzz_'))
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        cases = fuzz(folder, args.duration, per_class, args.seed, args.jobs)
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    wall = time.perf_counter() - start
    print(f'fuzz: {len(cases)} cases ({per_class} per class, seed {args.seed}) on a '
          f'{args.duration:g} s drive, {args.jobs} jobs, {wall:.0f} s on {os.cpu_count()} cores')
    print(f'cases tried {len(cases)}, tracebacks {sum(c.traceback for c in cases)}, '
          f'value aborts {sum(c.value_abort for c in cases)}, '
          f'partial outputs left {sum(c.partial for c in cases)}, '
          f'non-finite estimates {sum(c.non_finite for c in cases)}')
    print('drum error: group-mean drum estimate - fault-free run over the time steps both have '
          "(steps: their share of the fault-free run's)")
    for line in summary_table(cases):
        print(line)
    if args.verbose:
        for c in cases:
            worst = rms_worst([e for g in GROUPS for e in c.errors.get(g, [])])
            print(f'  {c.fault_class}[{c.index}] exit {c.status}, drum RMS/worst {worst} K: '
                  f'{c.description}')
    for line in problem_lines(cases):
        print(line)


if __name__ == '__main__':
    main()
