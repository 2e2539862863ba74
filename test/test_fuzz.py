# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 8, the fuzz property in CI: one fuzzed case per fault class of ``benchmarks/bench_fuzz.py``.

Each case (random signal values, implausible values, time-stamp faults, frames that are not
classic J1939, damaged files) is a real file made from a simulated drive and replayed through
the real command line as its own process: no traceback, no abort caused by a signal value, no
partial output left, no non-finite estimate, and only the documented exit statuses.
"""

from helpers.bench_loader import load_benchmark
import pytest


def _bench():
    return load_benchmark('bench_fuzz')


@pytest.mark.slow
def test_one_case_per_fault_class_breaks_nothing(tmp_path):
    bench = _bench()
    cases = bench.fuzz(tmp_path, duration_s=30.0, per_class=1, seed=8, jobs=2)
    assert sorted(c.fault_class for c in cases) == sorted(bench.CLASSES)
    report = '\n'.join(bench.summary_table(cases) + bench.problem_lines(cases))
    assert [c for c in cases if c.traceback] == [], report
    assert [c for c in cases if c.value_abort] == [], report
    assert [c for c in cases if c.partial] == [], report
    assert [c for c in cases if c.non_finite] == [], report
    assert {c.status for c in cases} <= {0, 1, 3}, report
    # the value faults replay to the end, and are compared with the fault-free run
    for c in cases:
        if c.fault_class in bench.VALUE_CLASSES:
            assert c.status in (0, 3) and all(c.errors[g] for g in bench.GROUPS), c


def test_the_classifier_sees_a_traceback_a_value_abort_and_a_partial_output(tmp_path):
    bench = _bench()
    path = tmp_path / 'input.log'
    path.write_text('')
    case = bench.Case('values', 0, 'test', path, 'log', status=1)
    assert case.value_abort
    assert not bench.partial_left(case)
    (tmp_path / '.out.1234abcd.partial.csv').write_text('time_s\n')
    assert bench.partial_left(case)
    case.csv.write_text('time_s,distance_m\n1.0,nan\n')
    rows = bench.read_rows(case.csv)
    assert not bench.finite(rows[0]['distance_m'])
    assert bench.finite('1.5') and not bench.finite('') and not bench.finite('inf')
    assert bench.problems([case]) == [case]
