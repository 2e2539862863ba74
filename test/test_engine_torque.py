# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Engine braking as the bus reports it: EEC3 mapping, torque composition, estimator wiring."""

import dataclasses
import math

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.frames import CanFrame
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.measurement import Measurement
from brake_monitor.physics.engine_torque import compose_engine_torque, ENGINE_BRAKE_SOURCES, \
    EngineTorqueParams, FrictionModel, source_label, TorqueErrors, TorqueInputs
from brake_monitor.settings.files import load_parameters
from helpers.descent_truth import road, simulate
import pytest

MODEL = FrictionModel((40.0, 40.0, 15.0), 0.3)
ERRORS = TorqueErrors(0.03, 0.1, 0.1)


def _candump(line, t=1.0):
    can_id, data = line.split('#')
    raw = bytes.fromhex(data)
    return CanFrame(t, int(can_id, 16), True, raw, len(raw))


def test_eec3_real_frame_is_five_percent_friction():
    # ../shared/j1939/signals.md, "Engine braking as the bus reports it": 18FEDF00#82FFFFFF7DE70300
    # is EEC3 from SA 0x00 with SPN 514 = 0x82 - 125 = 5 % and SPN 2978 = 0x7D - 125 = 0 %.
    ms = {m.name: m for m in J1939Ingest().feed(_candump('18FEDF00#82FFFFFF7DE70300'))}
    assert ms['nominal_friction_torque_fraction'].value == pytest.approx(0.05)
    assert ms['engine_parasitic_loss_fraction'].value == pytest.approx(0.0)
    assert ms['nominal_friction_torque_fraction'].source_address == 0x00


def _inputs(**kw):
    base = {'coupled': True, 'fuel_cut': True, 'engine_rpm': 1500.0, 'reference_nm': 2500.0,
            'friction_fraction': None, 'actual_fraction': None, 'retarder_nm': None,
            'table6_nm': 1200.0}
    base.update(kw)
    return TorqueInputs(**base)


def test_friction_model_is_the_fmep_quadratic():
    assert MODEL.torque_nm(1000.0) == pytest.approx(95.0)
    assert MODEL.torque_nm(2000.0) == pytest.approx(180.0)
    assert MODEL.torque_nm(math.nan) == 0.0
    assert FrictionModel((-500.0, 0.0, 0.0), 0.1).torque_nm(1500.0) == 0.0  # never negative


def test_composition_friction_plus_engine_retarder_never_twice():
    eec3 = compose_engine_torque(_inputs(friction_fraction=0.05, retarder_nm=900.0), MODEL,
                                 ERRORS)
    assert eec3.source == 'eec3+erc1'
    assert eec3.braking_nm == pytest.approx(0.05 * 2500.0 + 900.0)
    assert eec3.braking_std_nm == pytest.approx(math.hypot(0.03 * 2500.0, 0.1 * 900.0))
    model = compose_engine_torque(_inputs(retarder_nm=900.0), MODEL, ERRORS)
    assert model.source == 'model+erc1'
    assert model.braking_nm == pytest.approx(MODEL.torque_nm(1500.0) + 900.0)
    # no ERC1 of the engine retarder: Table 6 is the whole engine braking (friction included)
    t6 = compose_engine_torque(_inputs(friction_fraction=0.05), MODEL, ERRORS)
    assert (t6.source, t6.braking_nm, t6.friction_nm) == ('table6', 1200.0, 0.0)
    assert t6.braking_std_nm == pytest.approx(120.0)
    only = compose_engine_torque(_inputs(friction_fraction=0.05), MODEL, ERRORS, 'friction')
    assert (only.source, only.braking_nm) == ('eec3', pytest.approx(125.0))
    assert compose_engine_torque(_inputs(), MODEL, ERRORS, 'friction').source == 'model'
    off = compose_engine_torque(_inputs(coupled=False, retarder_nm=900.0), MODEL, ERRORS)
    assert (off.source, off.braking_nm, off.drive_nm) == ('none', 0.0, 0.0)
    assert {source_label(c.code) for c in (eec3, model, t6, only, off)} <= set(
        ENGINE_BRAKE_SOURCES)


def test_fuel_on_drive_torque_is_actual_minus_friction():
    # EEC1 SPN 513 does not include the friction (signals.md): net = (513 - 514) x 544.
    drive = compose_engine_torque(_inputs(fuel_cut=False, friction_fraction=0.06,
                                          actual_fraction=0.40), MODEL, ERRORS)
    assert drive.braking_nm == 0.0 and drive.source == 'none'
    assert drive.drive_nm == pytest.approx((0.40 - 0.06) * 2500.0)
    assert drive.drive_std_nm == pytest.approx(math.hypot(75.0, 75.0))
    no_513 = compose_engine_torque(_inputs(fuel_cut=False), MODEL, ERRORS)
    assert no_513.drive_nm == 0.0


def _with(measurements, name, value, sa=0, period_s=0.25):
    """Add ``name = value`` every ``period_s`` at the wheel-speed stamps."""
    extra = [Measurement(m.timestamp, name, value, sa) for m in measurements
             if m.name == 'wheel_speed_mps'][::max(int(period_s / 0.1), 1)]
    return sorted(measurements + extra, key=lambda m: m.timestamp)


def _retarder(truth, fraction=-0.5, reference=2000.0):
    ms = _with(truth.measurements, 'retarder_torque_fraction', fraction, sa=15, period_s=0.1)
    return sorted(ms + [Measurement(0.001, 'retarder_reference_torque_nm', reference, 15),
                        Measurement(0.001, 'engine_reference_torque_nm', 2500.0, 0)],
                  key=lambda m: m.timestamp)


def test_estimator_uses_eec3_friction_beside_erc1(config):
    truth = simulate(config, road((3000.0, -0.07)), duration_s=20.0, gear=9)
    ms = _with(_retarder(truth), 'nominal_friction_torque_fraction', 0.05)
    est = Estimator(config).update_all(ms)[-1]
    veh = config.vehicle
    per_nm = veh.gear_ratio(9) * veh.final_drive_ratio * veh.driveline_efficiency / \
        veh.tyre_rolling_radius_m
    assert source_label(est.engine_brake_source) == 'eec3+erc1'
    assert est.engine_brake_force_n == pytest.approx((0.05 * 2500.0 + 1000.0) * per_nm)
    assert est.engine_friction_torque_nm == pytest.approx(125.0)
    assert est.engine_brake_std_n == pytest.approx(
        math.hypot(0.03 * 2500.0, 0.1 * 1000.0) * per_nm)
    # use_eec3 false: the friction model instead, reported as such
    params = dict(load_parameters().for_node('estimator'), **{'engine_torque.use_eec3': False})
    blind = Estimator(config, params).update_all(ms)[-1]
    assert source_label(blind.engine_brake_source) == 'model+erc1'
    # no ERC1 and no EEC3: Table 6 as before, with its 10 % std
    t6 = Estimator(config).update_all(truth.measurements)[-1]
    assert source_label(t6.engine_brake_source) == 'table6'
    assert t6.engine_brake_std_n == pytest.approx(0.1 * t6.engine_brake_force_n)


def test_estimator_drive_force_with_fuel_on(config):
    truth = simulate(config, road((3000.0, -0.07)), duration_s=10.0, gear=9)
    ms = [m._replace(value=0.3) if m.name == 'driver_demand_torque_fraction' else m
          for m in truth.measurements if m.name != 'actual_engine_torque_fraction']
    ms = _with(_with(ms, 'nominal_friction_torque_fraction', 0.06),
               'actual_engine_torque_fraction', 0.32, period_s=0.1)
    est = Estimator(config).update_all(ms)[-1]
    veh = config.vehicle
    per_nm = veh.gear_ratio(9) * veh.final_drive_ratio * veh.driveline_efficiency / \
        veh.tyre_rolling_radius_m
    ref = config.vehicle.max_torque_nm  # no EC1 here: the configured maximum torque
    assert not est.engine_braking and est.engine_brake_force_n == 0.0
    assert est.drive_force_n == pytest.approx((0.32 - 0.06) * ref * per_nm)
    assert est.drive_force_std_n > 0.0


def test_engine_torque_params_come_from_the_schema():
    p = EngineTorqueParams.defaults()
    assert p.use_eec3 and p.without_retarder == 'table6' and len(p.friction_nm) == 3
    assert dataclasses.replace(p, friction_nm=(10.0, 0.0, 0.0)).friction_model().torque_nm(
        1500.0) == 10.0
