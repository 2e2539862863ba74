# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Exceptions for expected failures: each carries a one-line message for the user."""

from os import PathLike
from typing import Union

#: Where parameters came from, for messages: a file name or path (None: not from a file).
ParameterSource = Union[str, 'PathLike[str]', None]


class BrakeMonitorError(Exception):
    """An expected failure; command-line tools print ``str(err)`` and exit non-zero."""


class ConfigError(BrakeMonitorError):
    """
    A parameter is missing, misspelt, of the wrong type or out of range.

    The message names the file (when there is one) and the parameter.
    """

    def __init__(self, parameter: str, problem: str, source: ParameterSource = None) -> None:
        self.parameter = parameter
        self.problem = problem
        self.source = source
        where = f'{source}: ' if source else ''
        super().__init__(f"{where}parameter '{parameter}': {problem}")


class InputError(BrakeMonitorError):
    """A data file (bag, log, profile CSV) cannot be used; the message names it."""


#: Exit status of a command that completed with data problems (said on stderr); cli.py.
EXIT_DATA_PROBLEMS = 3
