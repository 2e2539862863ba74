# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the look-ahead along the bundled G4218 profile (advice/lookahead.py).

Times, at the top of the 48 km descent (the longest prediction), one prediction along the
road at constant speed (the gear as driven), the safe-speed search to the bottom, and one
whole :meth:`~brake_monitor.advice.lookahead.LookAhead.assess` (what the advisor does every
``lookahead.period_s``), and one map-matching fix; prints milliseconds per call and the share
of one core at the default period.

    python benchmarks/bench_lookahead.py [--repeat N]
"""

import argparse
import math
from pathlib import Path
import sys
import time

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from brake_monitor.advice.advisor import Advisor  # noqa: E402
from brake_monitor.estimation.estimator import Estimate  # noqa: E402
from brake_monitor.physics.resistances import air_density  # noqa: E402
from brake_monitor.settings.files import load_parameters  # noqa: E402


def _estimate(config):
    return Estimate(
        timestamp=0.0, distance_m=0.0, speed_mps=60 / 3.6, acceleration_mps2=0.0,
        grade=-0.024, grade_std=0.0, altitude_m=1480.0, altitude_std_m=1.0,
        grade_outage=False, group_names=config.drums.names,
        drum_temperature_c=(40.0, 40.0, 40.0), drum_temperature_std_c=(5.0, 5.0, 5.0),
        drum_initialised=True, ambient_c=18.0, ambient_known=True,
        air_density_kg_m3=air_density(18.0, 85.0), mass_kg=config.vehicle.mass_kg, gear=12,
        engine_speed_rpm=math.nan, engine_braking=True, engine_brake_measured=False,
        engine_brake_force_n=0.0, engine_brake_in_range=True, retarder_force_n=0.0,
        braking=True, service_brake_force_n=0.0, service_brake_power_w=0.0,
        drum_power_w=(0.0, 0.0, 0.0), force_std_n=0.0)


def _time(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def main(argv=None):
    """Run the benchmark; print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args(argv)
    params = load_parameters().for_node('advisor')
    params['lookahead.road_profile_file'] = 'g4218.csv'
    from brake_monitor.settings.model import config_from_params
    advisor = Advisor(config_from_params(params), params)
    la = advisor.lookahead
    e = _estimate(advisor.config)
    la.matcher.fix(float(la.profile.lat_deg[0]), float(la.profile.lon_deg[0]))
    steps = int(math.ceil(la.profile.length_m / la.settings.step_m))
    predict = _time(lambda: la.predict(e, 0.0, e.speed_mps, None), args.repeat)
    search = _time(lambda: la.safe_speed(e, 0.0, advisor.settings.warning_temperature_c),
                   args.repeat)
    whole = _time(lambda: la.assess(e), args.repeat)
    lat, lon = float(la.profile.lat_deg[100]), float(la.profile.lon_deg[100])
    fix = _time(lambda: [la.matcher.fix(lat, lon) for _ in range(100)], args.repeat) / 100
    print(f'G4218 profile: {la.profile.length_m / 1000:.1f} km, {steps} steps of '
          f'{la.settings.step_m:g} m')
    print(f'prediction along the road (gear as driven): {predict:.2f} ms')
    print(f'safe speed and gear to the bottom:          {search:.2f} ms')
    print(f'whole look-ahead (assess):                  {whole:.2f} ms, every '
          f'{la.settings.period_s:g} s = {whole / 10 / la.settings.period_s:.2f} % of a core')
    print(f'map matching, one fix:                      {fix * 1e3:.1f} us')


if __name__ == '__main__':
    main()
