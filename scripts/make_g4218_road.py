# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Developer aid: write config/roads/g4218.csv and .gpx, the bundled G4218 road profile.

Usage: python scripts/make_g4218_road.py [OUT_DIR]. The profile is the simulator's built-in
``g4218`` (seed 1): paper Table 1's two sections (ZK81+930 to ZK63+700, 18.230 km, 436.983 m
drop; ZK52+510 to ZK33+545, 18.965 km, 384.01 m) and the 11.148 km between them, with the
seeded local grades of sim/profiles.py; the positions are the simulator's road alignment of
seed 1 (sim/writer.Route), so ``brake-monitor simulate g4218 --seed 1`` drives exactly this
road. Sampled every 20 m and at every section end.
"""

from pathlib import Path
import sys

from brake_monitor.sim.profiles import builtin_profile, CONNECTOR, SECTION1, SECTION2
from brake_monitor.sim.writer import Route
from brake_monitor.sources.road_files import RoadFile, write_road_csv, write_road_gpx
import numpy as np

SOURCE = ("G4218 Ya'an-Kangding, paper Table 1 (sections 1 and 2, lengths and height "
          'differences as printed; mean grades follow from them) and the 11.148 km between; '
          'local grades synthetic (brake_monitor.sim.profiles, seed 1); positions synthetic '
          "(the simulator's alignment of seed 1 near the G4218 line), not surveyed.")


def main(out=Path('config/roads')):
    """Write g4218.csv and g4218.gpx into ``out``."""
    profile = builtin_profile('g4218', 1)
    ends = np.cumsum([0.0, SECTION1.length_m, CONNECTOR.length_m, SECTION2.length_m])
    x = np.unique(np.concatenate((np.arange(0.0, profile.length_m, 20.0), ends)))
    z = profile.elevation_at(x)
    lat, lon, _ = Route(profile, np.random.default_rng([1, 5])).at(x)
    sections = ((0.0, 'section 1: ZK81+930 to ZK63+700 (Table 1)'),
                (float(ends[1]), 'between the sections (11.148 km, Table 1)'),
                (float(ends[2]), 'section 2: ZK52+510 to ZK33+545 (Table 1)'))
    road = RoadFile('g4218', SOURCE, x, z, lat, lon, sections)
    out.mkdir(parents=True, exist_ok=True)
    write_road_csv(out / 'g4218.csv', road, header='G4218 road profile. ' + SOURCE +
                   '\nchainage_m: horizontal, from ZK81+930; elevation_m; lat, lon: WGS 84 deg;'
                   '\nsection: the grade section that starts at this point.')
    write_road_gpx(out / 'g4218.gpx', road, SOURCE)


if __name__ == '__main__':
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path('config/roads'))
