# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Shared by the replay tests: simulated field-test bags and broken bags.

Bags come from the package's own simulator through its command line (``brake-monitor
simulate``), so they are what a user gets; the broken ones are written with rosbags directly.
"""

from pathlib import Path
import shutil

from brake_monitor import cli

ROOT = Path(__file__).resolve().parents[2]


def simulate_bag(path, *options):
    """Write a simulated field-test bag to ``path`` with ``brake-monitor simulate``."""
    status = cli.main(['simulate', '--out', str(path), '--quiet', *options])
    assert status == 0, f'brake-monitor simulate {options} failed'
    return Path(path)


_STEEP_MINUTE = {}


def steep_minute_bag(tmp_path_factory):
    """
    Return one minute of the steep descent as ``brake-monitor simulate`` writes it (read-only).

    Thermocouples, truth and background traffic (400 frames/s), as the bundled bag; simulated
    once per test session for the replay tests (test_replay_cli, test_replay_mcap).
    """
    key = str(tmp_path_factory.getbasetemp())
    if key not in _STEEP_MINUTE:
        _STEEP_MINUTE[key] = simulate_bag(tmp_path_factory.mktemp('steep_minute') / 'steep',
                                          '--profile', 'steep_short', '--duration', '60',
                                          '--rate', '400')
    return _STEEP_MINUTE[key]


def bag_file(bag):
    """Return the storage file (.mcap / .db3) of a bag folder."""
    bag = Path(bag)
    if bag.is_file():
        return bag
    files = sorted(p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3'))
    assert len(files) == 1, files
    return files[0]


def truncated_copy(bag, dest, fraction=0.5):
    """Copy ``bag`` to ``dest`` with its storage file cut at ``fraction`` of its size."""
    shutil.copytree(bag, dest)
    storage = bag_file(dest)
    data = storage.read_bytes()
    storage.write_bytes(data[:int(len(data) * fraction)])
    return Path(dest)


def write_other_bag(path, topic, msgtype, n=10):
    """Write an MCAP bag with ``n`` messages of a standard type on ``topic`` (no CAN frames)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    cls = store.types[msgtype]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        for i in range(n):
            if msgtype == 'std_msgs/msg/String':
                msg = cls(data=f'not a CAN frame {i}')
            else:
                Time = store.types['builtin_interfaces/msg/Time']
                Header = store.types['std_msgs/msg/Header']
                msg = cls(header=Header(stamp=Time(sec=1_700_000_000 + i, nanosec=0),
                                        frame_id='drum'), temperature=20.0 + i, variance=0.0)
            writer.write(conn, (1_700_000_000 + i) * 1_000_000_000,
                         store.serialize_cdr(msg, msgtype))
    return Path(path)
