# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The fleet mapping file: which parameter files and which truck id belong to a drive.

YAML, one list of rules, first match wins::

    # trucks.yaml
    truck_pattern: 'trucks/(?P<truck>[^/]+)/'   # optional: truck id from the path (regex)
    trucks:
      - match: '*/truck_a/*'          # glob over the drive's absolute path (fnmatch: * spans /)
        truck: A                      # optional: the truck id of these drives
        params: [truck_a.yaml]        # parameter files, relative to this mapping file
      - match: '*/truck_b/*'
        params: [truck_b.yaml, winter.yaml]

A drive's parameter files are the ``--params`` files of the command, then those of its rule
(later files win, as in ``brake-monitor replay --params``). Its truck id, in this order: the
rule's ``truck`` (an explicit choice of the user wins), the VIN the bus carries (VI, PGN 65260,
when the replay reads one; :func:`~brake_monitor.fleet.drive.replay_drive` applies it), the
named group ``truck`` (else the first group) of ``truck_pattern`` searched in the path, else
the name of the drive's folder.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import fnmatch
import os
from pathlib import Path
import re
from typing import Any, Optional

from brake_monitor.errors import ConfigError, InputError
from brake_monitor.sources.paths import printable


@dataclass(frozen=True)
class Rule:
    """One mapping rule: a glob over the drive path, its truck id and parameter files."""

    match: str
    params: tuple[str, ...] = ()
    truck: Optional[str] = None


@dataclass(frozen=True)
class Mapping:
    """The rules of a mapping file (none: every drive gets the command's ``--params``)."""

    rules: tuple[Rule, ...] = ()
    truck_pattern: Optional[re.Pattern[str]] = None
    source: Optional[str] = None
    base_params: tuple[str, ...] = field(default=())

    def rule_for(self, path: str) -> Optional[Rule]:
        """Return the first rule whose ``match`` glob matches ``path`` (None: no rule)."""
        for rule in self.rules:
            if fnmatch.fnmatchcase(path, rule.match):
                return rule
        return None

    def params_for(self, path: str) -> tuple[str, ...]:
        """Return the parameter files of the drive at ``path`` (``--params`` then the rule's)."""
        rule = self.rule_for(path)
        return self.base_params + (rule.params if rule is not None else ())

    def rule_truck(self, path: str) -> Optional[str]:
        """Return the truck id the matching rule names (None: the VIN, if any, decides)."""
        rule = self.rule_for(path)
        return rule.truck if rule is not None and rule.truck else None

    def truck_for(self, path: str) -> str:
        """Return the truck id of ``path`` from the mapping (rule, pattern, else its folder)."""
        rule = self.rule_for(path)
        if rule is not None and rule.truck:
            return rule.truck
        if self.truck_pattern is not None:
            m = self.truck_pattern.search(path)
            if m is not None:
                named = m.groupdict().get('truck')
                value = named if named is not None else (m.group(1) if m.groups() else m.group(0))
                if value:
                    return value
        return Path(path).parent.name or path


def _strings(value: Any, name: str, source: str) -> tuple[str, ...]:
    if isinstance(value, str):
        return (value,)
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise ConfigError(name, f'must be a file name or a list of them, not {value!r}', source)


def _rule(entry: Any, index: int, folder: Path, source: str) -> Rule:
    where = f'trucks[{index}]'
    if not isinstance(entry, dict):
        raise ConfigError(where, f'must be a mapping with match and params, not {entry!r}',
                          source)
    unknown = sorted(set(entry) - {'match', 'params', 'truck'})
    if unknown:
        raise ConfigError(f'{where}.{unknown[0]}', 'unknown key (match, params, truck)', source)
    match = entry.get('match')
    if not isinstance(match, str) or not match:
        raise ConfigError(f'{where}.match', 'must be a glob pattern over the drive path',
                          source)
    params = _strings(entry.get('params', []), f'{where}.params', source)
    resolved = []
    for p in params:
        path = (folder / p).resolve()
        if not path.is_file():
            raise ConfigError(f'{where}.params', f'{printable(p)}: no such parameter file '
                              f'(relative to {printable(folder)})', source)
        resolved.append(str(path))
    truck = entry.get('truck')
    if truck is not None and not isinstance(truck, (str, int)):
        raise ConfigError(f'{where}.truck', f'must be a name, not {truck!r}', source)
    return Rule(match, tuple(resolved), None if truck is None else str(truck))


def load_mapping(path: Optional[str | os.PathLike[str]],
                 base_params: Sequence[str | os.PathLike[str]] = ()) -> Mapping:
    """
    Return the Mapping of the YAML file ``path`` (None: no rules) over ``base_params``.

    ConfigError naming the file and the key for a malformed file; InputError when it cannot
    be read.
    """
    base = tuple(str(Path(p).resolve()) for p in base_params)
    if path is None:
        return Mapping(base_params=base)
    import yaml
    source = printable(path)
    try:
        data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except OSError as err:
        raise InputError(f'{source}: cannot read the mapping file: {err.strerror}') from None
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f'{source}: not a YAML mapping file: {first}') from None
    if not isinstance(data, dict):
        raise ConfigError('trucks', 'the mapping file must hold a mapping with a list '
                          "'trucks'", source)
    unknown = sorted(set(data) - {'trucks', 'truck_pattern'})
    if unknown:
        raise ConfigError(unknown[0], 'unknown key (trucks, truck_pattern)', source)
    entries = data.get('trucks') or []
    if not isinstance(entries, list):
        raise ConfigError('trucks', 'must be a list of rules', source)
    folder = Path(path).resolve().parent
    rules = tuple(_rule(e, i, folder, source) for i, e in enumerate(entries))
    pattern = data.get('truck_pattern')
    compiled = None
    if pattern is not None:
        if not isinstance(pattern, str):
            raise ConfigError('truck_pattern', 'must be a regular expression', source)
        try:
            compiled = re.compile(pattern)
        except re.error as err:
            raise ConfigError('truck_pattern', f'not a regular expression: {err}',
                              source) from None
    return Mapping(rules, compiled, source, base)
