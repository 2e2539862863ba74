# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Frame sources: live python-can buses, ROS 2 bags and CAN log files, all yielding CanFrame.

Every source is a :class:`~brake_monitor.sources.base.FrameReader` (iteration,
``read_arrays``, ``close``, ``with``). ``open_frame_source(path_or_params)`` picks the source: a
path goes to the reader registered for it (:func:`~brake_monitor.sources.base.register_reader`):
a bag directory, ``.mcap`` or ``.db3`` -> :class:`~brake_monitor.sources.bag.BagFrameReader`;
any other file -> :class:`~brake_monitor.sources.logfile.LogFrameReader`; a mapping with
``interface`` -> :class:`~brake_monitor.sources.live.LiveFrameSource`. Pace any of them with
:func:`~brake_monitor.sources.replay.paced`.
"""

from collections.abc import Mapping
import os
from pathlib import Path
from typing import Any, Optional, Union

from brake_monitor.errors import InputError
from brake_monitor.sources import bag, logfile  # noqa: F401 - they register their readers
from brake_monitor.sources.base import FrameReader, reader_class

_FILE_KEYS = ('path', 'file', 'bag')


def open_frame_source(path_or_params: Union[str, 'os.PathLike[str]', Mapping[str, Any]],
                      bag_options: Optional[Mapping[str, Any]] = None,
                      log_options: Optional[Mapping[str, Any]] = None,
                      **options: Any) -> FrameReader:
    """
    Return the FrameReader of a file path or a parameter mapping.

    Paths: bag (directory, ``.mcap``, ``.db3``; option ``topic``, ``timestamps``) or log file
    (options ``fmt``, ``strict``, ``console_time``); ``bag_options`` / ``log_options`` apply
    only when the path turns out to be a bag / a log (a command that takes either).
    Mapping: ``{'interface': 'socketcan', 'channel': 'can0', 'bitrate': 250000, ...}`` -> live
    bus (see LiveFrameSource), or
    ``{'path': FILE, ...options}``. Raises InputError / ConfigError with a one-line message.
    """
    if isinstance(path_or_params, Mapping):
        params = dict(path_or_params)
        params.update(options)
        for key in _FILE_KEYS:
            if key in params:
                return open_frame_source(params.pop(key), **params)
        if 'interface' in params:
            from brake_monitor.sources.live import LiveFrameSource
            return LiveFrameSource(**params)
        raise InputError('frame source parameters need "interface" (live bus) or "path" '
                         f'(bag or log file); got {sorted(params)}')
    path = Path(path_or_params)
    if not path.exists():
        raise InputError(f'{path}: no such file or bag')
    cls = reader_class(path)
    if cls is None:
        raise InputError(f'{path}: no frame reader registered for this kind of file')
    by_kind: dict[Optional[str], Optional[Mapping[str, Any]]] = {'bag': bag_options,
                                                                 'log': log_options}
    kind_options = by_kind.get(cls.kind)
    # a registered reader class opens ``cls(path, **options)`` (register_reader); FrameReader
    # itself declares no constructor
    return cls(path, **{**(kind_options or {}), **options})  # type: ignore[call-arg]
