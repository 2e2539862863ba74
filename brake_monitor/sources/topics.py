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
