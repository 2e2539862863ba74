# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: filter consistency, NEES of the drum and grade filters on simulated drives (issue 9).

The normalised estimation error squared of a state with standard deviation sigma is
``NEES = (x_hat - x)^2 / sigma^2``; for a consistent filter its mean is 1 per state (chi-square
with one degree of freedom). Errors of a filter are correlated in time, so the mean over a
drive is compared with the two-sided 95 % chi-square interval of ``N_eff`` independent samples,
``N_eff = duration / correlation time`` (``DRUM_CORRELATION_S``, ``GRADE_CORRELATION_S``):
``[chi2.ppf(0.025, N_eff k) / N_eff, chi2.ppf(0.975, N_eff k) / N_eff]`` for ``k`` states (one
per drum group; one grade). Drums run blind (no thermocouples) against the simulator's truth
(the mean of each group's drums); the grade against the truth grade.

Prints per drive: mean NEES of the drum groups (k = groups) and of the grade, their bounds and
whether they are inside. Usage: ``python benchmarks/bench_consistency.py [--duration 600]
[--thermal-model two_node] [--profile] [--set NAME=VALUE]`` (the drum filter's process model,
default the package's; ``--profile``: the estimator also gets a surveyed road profile of each
drive as its grade measurement, ``grade.profile.*``, issue 9: the drum filter must stay
consistent when the grade is known well; ``--set``: an estimator parameter, e.g.
``drum.model_force_std_fraction=0``).
"""

import argparse
import dataclasses

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import get_profile
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import FieldLogger, LoggerSettings
import numpy as np
from scipy.stats import chi2
import yaml

#: Correlation time of the drum temperature error (s): the thermal time constant's order.
DRUM_CORRELATION_S = 120.0
#: Correlation time of the grade error (s): a few force-balance windows / GNSS fixes.
GRADE_CORRELATION_S = 20.0


@dataclasses.dataclass
class Nees:
    """Mean NEES of one filter over a drive and its chi-square bounds."""

    name: str
    mean: float
    low: float
    high: float
    states: int
    samples: float

    @property
    def inside(self) -> bool:
        """Return True when the mean lies within the bounds."""
        return self.low <= self.mean <= self.high


def bounds(n_eff: float, states: int, level: float = 0.95) -> tuple[float, float]:
    """Return the two-sided chi-square interval of a mean NEES of ``n_eff`` samples."""
    dof = max(n_eff, 1.0) * states
    alpha = (1.0 - level) / 2.0
    return (float(chi2.ppf(alpha, dof)) / max(n_eff, 1.0),
            float(chi2.ppf(1.0 - alpha, dof)) / max(n_eff, 1.0))


def simulated_drive(profile_name, speed_kmh, duration_s, truth='independent', seed=1,
                    mass_kg=None):
    """Return ``(SimResult, frames, logger settings)`` of one simulated drive."""
    config = load_config()
    result = simulate(get_profile(profile_name, seed), config, speed_kmh=speed_kmh,
                      duration_s=duration_s, seed=seed,
                      truck=TruckSettings(truth=truth, mass_kg=mass_kg))
    settings = LoggerSettings()
    return result, list(FieldLogger(result, settings).frames()), settings


def estimates_of(frames, params=None, road_profile=None):
    """
    Return the Estimates of ``frames`` (blind: no thermocouples unless ``params`` say).

    ``road_profile``: a RoadProfile given to the estimator as a grade measurement.
    """
    if params is None:
        params = dict(load_parameters().for_node('estimator'),
                      **{'drum.use_thermocouples': False})
    ingest = J1939Ingest()
    est = Estimator(load_config(), params)
    if road_profile is not None:
        est.set_road_profile(road_profile)
    out = []
    for f in frames:
        for m in ingest.feed(f):
            out.extend(est.update(m))
    out.extend(est.flush())
    return out


def nees(result, estimates, start_s, warmup_s=30.0) -> tuple[Nees, Nees]:
    """Return the drum and grade :class:`Nees` of ``estimates`` against ``result``'s truth."""
    t = np.array([e.timestamp for e in estimates]) - start_s
    keep = t >= warmup_s
    groups = estimates[0].group_names
    member = np.array(result.drums.group)
    drum_t = result.at('drum_temp_c', t)
    truth = np.stack([drum_t[:, member == g].mean(axis=1) for g in groups], axis=1)
    est = np.array([e.drum_temperature_c for e in estimates])
    std = np.array([e.drum_temperature_std_c for e in estimates])
    drum_nees = np.sum(((est - truth) / std) ** 2, axis=1)[keep]
    grade = np.array([e.grade for e in estimates])
    grade_std = np.array([e.grade_std for e in estimates])
    grade_nees = (((grade - result.at('grade', t)) / grade_std) ** 2)[keep]
    duration = float(t[keep][-1] - t[keep][0]) if keep.any() else 0.0
    n_drum = duration / DRUM_CORRELATION_S
    n_grade = duration / GRADE_CORRELATION_S
    k = len(groups)
    return (Nees('drums', float(np.mean(drum_nees)) / 1.0, *bounds(n_drum, k), k, n_drum),
            Nees('grade', float(np.mean(grade_nees)), *bounds(n_grade, 1), 1, n_grade))


def surveyed_profile(result, logger, positions=True):
    """Return the drive's road as a survey gives it (bench_grade_mass.py's surveyed profile)."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parent / 'bench_grade_mass.py'
    spec = importlib.util.spec_from_file_location('bench_grade_mass', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.surveyed_profile(result, logger, positions)


def main():
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=600.0)
    parser.add_argument('--thermal-model', default=None,
                        help="drum.thermal_model of the filter (default: the package's)")
    parser.add_argument('--profile', action='store_true',
                        help='give the estimator a surveyed profile of each drive (issue 9)')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='an estimator parameter (YAML value), repeatable')
    args = parser.parse_args()
    params = dict(load_parameters().for_node('estimator'), **{'drum.use_thermocouples': False})
    if args.thermal_model:
        params['drum.thermal_model'] = args.thermal_model
    for item in args.set:
        name, _, value = item.partition('=')
        params[name] = yaml.safe_load(value)
    drives = (('steep_short', 40.0, 'paper'), ('steep_short', 40.0, 'independent'),
              ('g4218_section1', 48.0, 'independent'))
    for profile, speed, truth in drives:
        result, frames, settings = simulated_drive(profile, speed, args.duration, truth)
        road = surveyed_profile(result, FieldLogger(result, settings), positions=True) \
            if args.profile else None
        drum, grade = nees(result, estimates_of(frames, params, road), settings.start_time_s)
        print(f'{profile} {speed:g} km/h, {truth} truth, {result.duration_s:.0f} s, '
              f"{params['drum.thermal_model']}{', surveyed profile' if road else ''}:")
        for n in (drum, grade):
            print(f'  {n.name:6s} mean NEES {n.mean:6.2f} (k = {n.states}, '
                  f'N_eff {n.samples:5.1f}) '
                  f'95 % bounds [{n.low:5.2f}, {n.high:5.2f}] '
                  f'{"inside" if n.inside else "OUTSIDE"}')


if __name__ == '__main__':
    main()
