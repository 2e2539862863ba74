# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Typed settings of one parameter group, built from the schema.

Each parameter is written once: its type, description, range and choices in
:mod:`brake_monitor.settings.schema`, its default value in ``config/*.yaml``. A settings class
(``EstimatorSettings``, ``GradeFilterParams``, ``DrumFilterParams``, ``AdvisorSettings``) is a
frozen dataclass that inherits :class:`ParameterGroup` and only lists its fields, without
defaults:

- ``NODE`` is the schema node of the group and ``PREFIX`` its dotted prefix (``'grade.'``; ``''``
  for top-level names); field ``f`` is the parameter ``PREFIX + name`` with ``name`` written
  with underscores for dots (``gear_rpm_margin`` is ``gear.rpm_margin``). Every field must
  have a schema entry (:meth:`ParameterGroup.parameter_names`).
- :meth:`ParameterGroup.from_params` picks the fields from a flat parameter dict (the
  ``for_node`` dict of :func:`~brake_monitor.settings.files.load_parameters`, or a node's
  declared parameters), runs each value through
  :func:`~brake_monitor.settings.files.check_value` (type, range, choices: the schema's checks,
  in that one place), turns arrays into tuples, then calls :meth:`ParameterGroup.validate`.
- ``validate`` holds the cross-field rules only (what one schema entry cannot say, e.g. a
  covariance matrix that must be positive definite).
- :meth:`ParameterGroup.defaults` builds the group from the package's ``config/*.yaml``, for
  tests, benchmarks and the simulator; change a field with :func:`dataclasses.replace` (which
  skips the schema's checks: the filters run ``validate`` again on what they are given).

Why not dataclass defaults: they repeated the YAML values, and the two drifted apart unnoticed.
"""

import dataclasses
from typing import Any, ClassVar, Self

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.settings.files import check_value, load_parameters, Params
from brake_monitor.settings.schema import SCHEMA


class ParameterGroup:
    """Mixin of a frozen settings dataclass whose fields are schema parameters (see module)."""

    # None only on the mixin itself; every settings class sets its node.
    NODE: ClassVar[str] = None  # type: ignore[assignment]
    PREFIX: ClassVar[str] = ''

    @classmethod
    def parameter_names(cls) -> dict[str, str]:
        """Return ``{field: parameter name}``; TypeError if a field has no schema entry."""
        names: dict[str, str] = {}
        for (node, name) in SCHEMA:
            if node == cls.NODE and name.startswith(cls.PREFIX):
                names[name[len(cls.PREFIX):].replace('.', '_')] = name
        # the subclasses are dataclasses; the mixin is not
        fields = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        missing = [f for f in fields if f not in names]
        if missing:
            raise TypeError(f'{cls.__name__}.{missing[0]} has no schema entry '
                            f'{cls.PREFIX}{missing[0]} of node {cls.NODE}')
        return {f: names[f] for f in fields}

    @classmethod
    def from_params(cls, params: Params, source: ParameterSource = None,
                    **context: Any) -> Self:
        """
        Build the group from a flat ``{name: value}`` dict; ConfigError names the parameter.

        ``context`` goes to :meth:`validate` (e.g. ``drums`` for the per-group lists).
        """
        names = cls.parameter_names()
        if cls.PREFIX:
            known = set(names.values())
            for name in params:
                if name.startswith(cls.PREFIX) and name not in known:
                    raise ConfigError(name, 'unknown parameter', source)
        values: dict[str, Any] = {}
        for field, name in names.items():
            if name not in params:
                raise ConfigError(name, 'not set (no default in config/ and none given)', source)
            value = check_value(SCHEMA[(cls.NODE, name)], params[name], source)
            values[field] = tuple(value) if isinstance(value, list) else value
        settings = cls(**values)
        settings.validate(source=source, **context)
        return settings

    @classmethod
    def defaults(cls, **context: Any) -> Self:
        """Build the group from the package's ``config/*.yaml`` (the only default values)."""
        pset = load_parameters()
        params = pset.for_node(cls.NODE)
        try:
            return cls.from_params(params, **context)
        except ConfigError as err:
            raise ConfigError(err.parameter, err.problem,
                              pset.source_of(err.parameter, cls.NODE)) from None

    def validate(self, source: ParameterSource = None) -> None:
        """Check the rules between fields (none here); ConfigError names parameter and file."""
