# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Topic names as a user gives them and as a bag records them: with or without the leading slash.

``ros2 bag record`` stores fully qualified names (``/from_can_bus``); the package's defaults
and parameter files name topics relative to the root namespace (``from_can_bus``). Both are
the same ROS topic, so every lookup of a topic by name (the CAN frames of a bag, the
reference topics of a replay, any topic given on the command line) goes through
:func:`topic_key`, the one rule for comparing names.
"""

from collections.abc import Iterable
import re
from typing import Optional


def topic_key(name: str) -> str:
    """Return the form a topic name is compared by: without its leading slash."""
    return name.lstrip('/')


def same_topic(a: str, b: str) -> bool:
    """Return True when ``a`` and ``b`` name the same topic (``/x`` is ``x``)."""
    return topic_key(a) == topic_key(b)


def resolve_topic(wanted: str, available: Iterable[str]) -> Optional[str]:
    """
    Return the name in ``available`` that ``wanted`` means, or None.

    The exact spelling wins when a bag holds both ``x`` and ``/x``; else the first name that
    is the same topic (:func:`same_topic`).
    """
    names = list(available)
    if wanted in names:
        return wanted
    return next((n for n in names if same_topic(n, wanted)), None)


#: Default topic pattern of test-rig drum thermocouples (``sensor_msgs/msg/Temperature``).
THERMOCOUPLE_PATTERN = 'test_rig/drum_temperature/<group>_<k>'
_PLACEHOLDERS = {'<group>': r'(?P<group>[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z][A-Za-z0-9]*)*)',
                 '<k>': r'(?P<k>[0-9]+)'}


def _pattern_regex(pattern: str) -> re.Pattern[str]:
    """Return the compiled regex of a thermocouple topic pattern (``<group>``, ``<k>``)."""
    key = topic_key(pattern)
    if '<group>' not in key:
        raise ValueError(f"thermocouple topic pattern '{pattern}' has no <group>")
    parts = re.split(r'(<group>|<k>)', key)
    return re.compile(''.join(_PLACEHOLDERS.get(p, re.escape(p)) for p in parts) + r'\Z')


def thermocouple_sensor(topic: str, pattern: str = THERMOCOUPLE_PATTERN) -> Optional[str]:
    """
    Return the sensor name ``<group>_<k>`` (or ``<group>``) a topic of ``pattern`` names.

    ``pattern`` holds ``<group>`` (a drum group name) and optionally ``<k>`` (the drum's
    number); both it and ``topic`` are compared without their leading slash, so
    ``/test_rig/drum_temperature/steer_1`` gives ``steer_1``. None: not such a topic.
    """
    match = _pattern_regex(pattern).match(topic_key(topic))
    if match is None:
        return None
    k = match.groupdict().get('k')
    return match['group'] if k is None else f"{match['group']}_{k}"


def thermocouple_topics(pattern: str, groups: Iterable[tuple[str, int]]) -> dict[str, str]:
    """
    Return ``{topic: sensor}`` of ``pattern`` for drum groups ``(name, count)``.

    With ``<k>`` in the pattern one topic per drum (k = 1..count), else one per group. The
    topics keep the pattern's spelling (relative: ``test_rig/...``).
    """
    _pattern_regex(pattern)  # ValueError for a pattern without <group>
    out = {}
    for name, count in groups:
        ks = range(1, count + 1) if '<k>' in pattern else [None]
        for k in ks:
            topic = pattern.replace('<group>', name).replace('<k>', str(k))
            out[topic] = name if k is None else f'{name}_{k}'
    return out
