# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Engine torque at the flywheel as the bus reports it: braking in fuel cut, drive with fuel on.

J1939 reports the parts of the engine's torque apart (../shared/j1939/signals.md, "Engine
braking as the bus reports it"): the engine's own friction and accessory drag in EEC3 SPN 514
(percent of the EC1 reference torque SPN 544; SPN 2978 parasitic losses beside it), the
compression / exhaust brake in ERC1 SPN 520 of the engine retarder (SA 0x0F, percent of RC
SPN 556), and the indicated torque in EEC1 SPN 513 (percent of SPN 544), which does not include
the friction. A driveline retarder (SA 0x10) brakes after the gearbox and is not composed here.

:func:`compose_engine_torque` forms, once per step, the flywheel torque with the source of each
part and its standard deviation:

- fuel cut, engine coupled: braking torque ``T_eb = T_friction + T_retarder`` (N m, >= 0) with
  ``T_friction = SPN 514 x SPN 544`` (source ``eec3``; plus the accessories' SPN 2978 with
  ``engine_torque.add_parasitic_losses``, for ECUs that report them apart), else the
  rpm-dependent friction model :class:`FrictionModel` (``model``), and
  ``T_retarder = |SPN 520| x SPN 556`` of the engine retarder. Without the engine retarder's
  ERC1 the whole engine braking is the paper's Table 6 (``table6``, which contains the
  friction), or the friction alone when configured (``engine_torque.without_retarder:
  friction``). Never one torque twice: Table 6 is used only where neither friction nor
  compression brake is composed from the bus.
- fuel on, engine coupled: drive torque ``T_drive = (SPN 513 - friction) x SPN 544``
  (model friction where EEC3 is missing); braking 0.
- not coupled (neutral, clutch open): both 0, source ``none``.

The source labels are :data:`ENGINE_BRAKE_SOURCES`; their index is the numeric code the
estimate carries (``engine_brake_source``).
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from brake_monitor.settings.typed import ParameterGroup

#: Where the flywheel braking torque came from (index = numeric code in the Estimate).
ENGINE_BRAKE_SOURCES = ('none', 'table6', 'eec3', 'model', 'eec3+erc1', 'model+erc1')
#: Reference speed of the friction polynomial (rpm).
FRICTION_RPM_UNIT = 1000.0


def source_code(label: str) -> int:
    """Return the numeric code of an engine-brake source label."""
    return ENGINE_BRAKE_SOURCES.index(label)


def source_label(code: float) -> str:
    """Return the label of a numeric source code ('' when not a known code)."""
    if code != code or not 0 <= code < len(ENGINE_BRAKE_SOURCES):
        return ''
    return ENGINE_BRAKE_SOURCES[int(code)]


@dataclass(frozen=True)
class FrictionModel:
    """
    Engine friction torque without EEC3: ``T_f(n) = c0 + c1 u + c2 u^2`` (N m), u = n / 1000 rpm.

    The quadratic in engine speed is the common friction mean effective pressure form
    (FMEP = a + b n + c n^2, Chen and Flynn; T_f = FMEP V_d / (4 pi) for a four-stroke engine),
    linear in its coefficients so ``calibrate`` fits it by least squares. Clipped at 0.
    ``std_fraction`` is its relative standard deviation.
    """

    coefficients_nm: tuple[float, float, float]
    std_fraction: float

    def torque_nm(self, engine_rpm: float) -> float:
        """Return the friction torque magnitude (N m, >= 0) at ``engine_rpm``."""
        if not math.isfinite(engine_rpm):
            return 0.0
        u = max(engine_rpm, 0.0) / FRICTION_RPM_UNIT
        c0, c1, c2 = self.coefficients_nm
        return max(c0 + c1 * u + c2 * u * u, 0.0)


@dataclass(frozen=True)
class EngineTorqueParams(ParameterGroup):
    """Parameters ``engine_torque.*`` of node ``estimator`` (defaults: config/estimator.yaml)."""

    NODE = 'estimator'
    PREFIX = 'engine_torque.'

    use_eec3: bool
    friction_nm: tuple
    friction_std_fraction: float
    reported_std_fraction: float
    without_retarder: str
    add_parasitic_losses: bool

    def friction_model(self) -> FrictionModel:
        """Return the :class:`FrictionModel` of ``friction_nm`` and its std."""
        c0, c1, c2 = (float(c) for c in self.friction_nm)
        return FrictionModel((c0, c1, c2), self.friction_std_fraction)


class TorqueInputs(NamedTuple):
    """
    Bus values at one step (None = not received or stale).

    ``friction_fraction`` SPN 514, ``actual_fraction`` SPN 513 (both of ``reference_nm``,
    SPN 544); ``retarder_nm`` the engine retarder's |SPN 520| x 556 (>= 0); ``table6_nm`` the
    Table 6 torque at the engine speed (the fallback); ``engine_rpm`` for the friction model.
    """

    coupled: bool
    fuel_cut: bool
    engine_rpm: float
    reference_nm: Optional[float]
    friction_fraction: Optional[float]  # SPN 514, plus SPN 2978 where configured
    actual_fraction: Optional[float]
    retarder_nm: Optional[float]
    table6_nm: float


class EngineTorque(NamedTuple):
    """Flywheel torques of one step (N m, magnitudes) with source and standard deviations."""

    braking_nm: float
    braking_std_nm: float
    source: str
    friction_nm: float
    retarder_nm: float
    drive_nm: float
    drive_std_nm: float

    @property
    def code(self) -> int:
        """Return the numeric code of :attr:`source`."""
        return source_code(self.source)


@dataclass(frozen=True)
class TorqueErrors:
    """Standard deviations of the torque sources (fractions)."""

    reported_std_fraction: float  # SPN 513 / 514: of the reference torque SPN 544
    retarder_std_fraction: float  # ERC1 SPN 520: of its value
    table6_std_fraction: float  # Table 6: of its value


def friction_torque_nm(inputs: TorqueInputs, model: FrictionModel,
                       errors: TorqueErrors) -> tuple[float, float, bool]:
    """Return ``(friction N m, std N m, measured)``: EEC3 SPN 514 x 544, else the model."""
    ref = inputs.reference_nm
    if inputs.friction_fraction is not None and ref:
        return (max(inputs.friction_fraction, 0.0) * ref,
                errors.reported_std_fraction * ref, True)
    t = model.torque_nm(inputs.engine_rpm)
    return t, model.std_fraction * t, False


def compose_engine_torque(inputs: TorqueInputs, model: FrictionModel, errors: TorqueErrors,
                          without_retarder: str = 'table6') -> EngineTorque:
    """
    Return the step's :class:`EngineTorque` (see the module docstring for the rules).

    ``without_retarder``: ``table6`` (no engine-retarder ERC1: Table 6 is the whole engine
    braking) or ``friction`` (the engine has no compression brake: friction alone).
    """
    if not inputs.coupled:
        return EngineTorque(0.0, 0.0, 'none', 0.0, 0.0, 0.0, 0.0)
    friction, friction_std, measured = friction_torque_nm(inputs, model, errors)
    if not inputs.fuel_cut:
        return _driving(inputs, friction, friction_std, errors)
    retarder = inputs.retarder_nm
    if retarder is None and without_retarder == 'table6':
        t6 = max(inputs.table6_nm, 0.0)
        return EngineTorque(t6, errors.table6_std_fraction * t6, 'table6', 0.0, 0.0, 0.0,
                            0.0)
    retarder = 0.0 if retarder is None else max(retarder, 0.0)
    label = 'eec3' if measured else 'model'
    if inputs.retarder_nm is not None:
        label += '+erc1'
    std = math.hypot(friction_std, errors.retarder_std_fraction * retarder)
    return EngineTorque(friction + retarder, std, label, friction, retarder, 0.0, 0.0)


def _driving(inputs: TorqueInputs, friction: float, friction_std: float,
             errors: TorqueErrors) -> EngineTorque:
    """Fuel on: drive torque (SPN 513 - friction) x 544 (0 when SPN 513 or 544 is missing)."""
    ref = inputs.reference_nm
    if inputs.actual_fraction is None or not ref:
        return EngineTorque(0.0, 0.0, 'none', friction, 0.0, 0.0, 0.0)
    drive = inputs.actual_fraction * ref - friction
    # SPN 513's error (a few % of the reference torque) is independent of the friction's.
    std = math.hypot(friction_std, errors.reported_std_fraction * ref)
    return EngineTorque(0.0, 0.0, 'none', friction, 0.0, drive, std)
