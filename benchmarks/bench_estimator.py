# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the estimator and advisor cores on the bundled field-test bag.

Decodes ``bags/steep_short`` once (J1939 ingest, not timed), then times
:class:`~brake_monitor.estimation.estimator.Estimator` over all its measurements and
:class:`~brake_monitor.advice.advisor.Advisor` over every estimate, and prints microseconds per
estimate and per advice and the real-time factor of the two cores together (an hour of
driving is 36,000 estimates at the CCVS 10 Hz output step).

    python benchmarks/bench_estimator.py [BAG] [--repeat N]
"""

import argparse
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from brake_monitor.advice.advisor import Advisor  # noqa: E402
from brake_monitor.estimation.estimator import Estimator  # noqa: E402
from brake_monitor.replay.pipeline import ReplayPipeline  # noqa: E402
from brake_monitor.sources import open_frame_source  # noqa: E402


def main(argv=None):
    """Run the benchmark; print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('bag', nargs='?', default=str(ROOT / 'bags' / 'steep_short'))
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args(argv)
    pipeline = ReplayPipeline(estimate=False)
    measurements = []
    for frame in open_frame_source(args.bag):
        measurements.extend(pipeline.feed(frame)[0])
    duration = measurements[-1].timestamp - measurements[0].timestamp
    config = Estimator.from_files().config
    best_est = best_adv = float('inf')
    for _ in range(args.repeat):
        est = Estimator.from_files()
        t0 = time.perf_counter()
        estimates = est.update_all(measurements)
        t1 = time.perf_counter()
        advisor = Advisor(config)
        for e in estimates:
            advisor.advise(e)
        t2 = time.perf_counter()
        best_est, best_adv = min(best_est, t1 - t0), min(best_adv, t2 - t1)
    n = len(estimates)
    print(f'{args.bag}: {len(measurements)} measurements over {duration:.1f} s, {n} estimates')
    print(f'estimator: {best_est:.3f} s, {best_est / n * 1e6:.0f} us per estimate, '
          f'{len(measurements) / best_est:,.0f} measurements/s')
    print(f'advisor:   {best_adv:.3f} s, {best_adv / n * 1e6:.0f} us per advice')
    total = best_est + best_adv
    print(f'both:      {duration / total:.0f}x real time; an hour of driving '
          f'({36000} estimates) in {total / n * 36000:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
