# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The signal table against published J1939 facts.

Source of the facts: SAE J1939-71 (parameter definitions) and J1939-21 (identifier, transport
protocol) as collected from the SAE J1939 Digital Annex (2018) in
../shared/j1939/signals.md. Each test reads that file and checks our table against it.
"""

from fractions import Fraction
import re

from brake_monitor.j1939.signals import make_id, pgn_of, STANDARD_PGNS
import pytest

BY_SPN = {s.spn: (d, s) for d in STANDARD_PGNS for s in d.signals}


@pytest.fixture
def signals_md(shared_dir):
    return (shared_dir / 'j1939' / 'signals.md').read_text()


def _number(text):
    """Return the leading number of a resolution / offset cell ('1/256 km/h' -> 1/256)."""
    text = text.replace('\u2212', '-').strip()
    m = re.match(r'(-?[\d.]+(?:e-?\d+)?)(?:/(\d+))?', text)
    if not m:
        return None
    value = float(m.group(1))
    return value / int(m.group(2)) if m.group(2) else value


def _rows(md):
    """Yield (spns, start_bits, length, resolution, offset) of the parameter-group table."""
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) != 9 or not re.match(r'\d+ ', cells[1]):
            continue
        spns = [int(m) for m in re.findall(r'(?:^|/ )(\d+) ', cells[1])]
        starts = [int(x) for x in cells[3].split('/')]
        yield spns, starts, int(cells[4]), cells[5], cells[6]


def test_spn_190_engine_speed(signals_md):
    # J1939-71 SPN 190 Engine Speed: EEC1 (PGN 61444) bytes 4-5, 0.125 rpm/bit, offset 0
    assert re.search(r'190 engine speed \| 4–5 \| 24 \| 16 \| 0\.125 rpm/bit \| 0 \|', signals_md)
    d, s = BY_SPN[190]
    assert (d.pgn, s.start_bit, s.length, s.scale, s.offset) == (61444, 24, 16, 0.125, 0.0)
    assert s.maximum == 8031.875  # 0xFAFF * 0.125, J1939-71 data range


def test_spn_84_wheel_based_speed(signals_md):
    # J1939-71 SPN 84: CCVS1 (PGN 65265) bytes 2-3, 1/256 km/h per bit
    assert '84 wheel-based vehicle speed | 2–3 | 8 | 16 | 1/256 km/h per bit' in signals_md
    d, s = BY_SPN[84]
    assert (d.pgn, s.start_bit, s.length, s.scale) == (65265, 8, 16, 1 / 256)
    assert abs(s.maximum - 250.996) < 1e-3


def test_spn_544_engine_reference_torque_needs_transport(signals_md):
    # J1939-71 SPN 544: EC1 (PGN 65251) bytes 20-21, 1 N m/bit; EC1 is longer than 8 bytes
    assert '544 engine reference torque | 20–21 | 152 | 16 | 1 N·m/bit' in signals_md
    d, s = BY_SPN[544]
    assert d.pgn == 65251 and s.start_bit == 152 and d.multipacket


def test_every_table_row_matches(signals_md):
    rows = list(_rows(signals_md))
    assert len(rows) >= 30
    seen = set()
    for spns, starts, length, resolution, offset in rows:
        for spn, start in zip(spns, starts):
            d, s = BY_SPN[spn]
            assert s.start_bit == start and s.length == length, spn
            res = _number(resolution) if 'bit' in resolution else None  # states, enums: 1
            assert s.scale == pytest.approx(res if res is not None else 1.0), spn
            off = _number(offset)
            assert s.offset == pytest.approx(off if off is not None else 0.0), spn
            seen.add(spn)
    # every SPN of the table is in signals.md (918 and 929 are named in parentheses)
    assert set(BY_SPN) - seen == {918, 929}


def test_parameter_ranges(signals_md):
    # J1939-71 Table 1 (signals.md "Parameter ranges"): valid, error indicator, not available
    table = {}
    for line in signals_md.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) == 4 and cells[0] in ('valid', 'error indicator', 'not available'):
            table[cells[0]] = [tuple(int(x, 16) for x in c.split('–')) if '–' in c
                               else (int(c, 16), int(c, 16)) for c in cells[1:]]
    for codes, i in (('A', 0), ('B', 1), ('C', 2)):
        s = next(s for _, s in BY_SPN.values() if s.codes == codes)
        valid_max, err_lo, err_hi, na_lo = s.raw_ranges()
        assert table['valid'][i] == (0, valid_max)
        assert table['error indicator'][i] == (err_lo, err_hi)
        assert table['not available'][i][0] == na_lo
    assert '2-bit states: 00 off/released, 01 on/pressed, 10 error, 11 not available' in \
        signals_md
    assert BY_SPN[597][1].raw_ranges() == (1, 2, 2, 3)


def test_pdu1_pdu2_identifier(signals_md):
    # J1939-21: PF < 240 (PDU1) -> PS is the destination, not part of the PGN
    assert 'when PF < 240 (PDU1, destination-specific) the' in signals_md
    assert pgn_of(0x18EA00F9) == (0xEA00, 0xF9, 0x00, 6)  # request to SA 0x00
    assert pgn_of(0x0CF00400) == (61444, 0x00, 0xFF, 3)  # EEC1 from engine #1
    assert pgn_of(0x14FEF121)[:2] == (65265, 0x21)  # CCVS at priority 5 from SA 0x21
    assert make_id(0xEC00, 0x00, 7, 0xFF) == 0x1CECFF00  # TP.CM to global, as in the MF4


def test_resolution_fractions_are_exact():
    # 1/256 and 1/128 are binary fractions: the table holds them exactly
    assert Fraction(BY_SPN[84][1].scale) == Fraction(1, 256)
    assert Fraction(BY_SPN[165][1].scale) == Fraction(1, 128)
