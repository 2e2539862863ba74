# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Advice a driver can act on (issue 10): when to speak, hysteresis, status, maximum safe speed.

The right-by-hand cases: a level road gives an unlimited safe distance and no gear advice; a
long constant grade at constant speed reaches the warning and fade limits where Eq. 11's
exact solution says (checked by stepping the thermal model); a stale input is STALE within
1 s. The GSRS second opinion is checked against the GSRS formulas of models/gsrs.md
(FHWA-RD-79-116 with the Wyoming coefficients) through brake_monitor.physics.gsrs.
"""

import dataclasses
import math

from brake_monitor.advice import status
from brake_monitor.advice.advisor import Advisor
from brake_monitor.advice.status import advice_level, AdviceLevel, Level, LevelHysteresis
from brake_monitor.errors import ConfigError
from brake_monitor.physics import gsrs
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.physics.engine_brake import engine_brake_force_n, engine_speed_rpm
from brake_monitor.settings.files import load_parameters
from helpers.advice_helpers import estimate, service_power_w
import numpy as np
import pytest

PARAMS = load_parameters().for_node('advisor')


def _advisor(config, **changes):
    return Advisor(config, dict(PARAMS, **changes))


def _drive(advisor, config, t0=100.0, n=1, dt=0.1, **kw):
    """Advise on ``n`` estimates ``dt`` apart from ``t0`` (same state); return the last."""
    for i in range(n):
        advice = advisor.advise(estimate(config, timestamp=t0 + i * dt, **kw))
    return advice


# -- right by hand ---------------------------------------------------------------------------

def test_level_road_unlimited_distance_no_gear_advice(config):
    """Level road, 60 km/h, any gear: no drum ever heats, nothing to say, OK."""
    advisor = _advisor(config)
    for gear in (12, 10, 6):
        advice = _drive(advisor, config, n=20, grade=0.0, gear=gear)
        assert advice.safe_distance_m == math.inf and advice.time_to_warning_s == math.inf
        assert advice.gear_advice == 0 and not advice.speaking
        assert advice.status_level == Level.OK and advice.status_message == 'drums within limits'
        # the maximum safe speed is the ceiling: nothing heats at any speed
        assert advice.max_safe_speed_mps == pytest.approx(PARAMS['max_speed.ceiling_mps'])


def _stepped_distance_m(config, e, gear, target_c, dt=0.5):
    """March Eq. 11 in ``dt`` steps at constant speed and grade until ``target_c`` (m)."""
    model = PaperDrumModel(config)
    power = service_power_w(config, e, gear)
    per_drum = np.asarray(drum_power_split_w(power, config.drums))
    temps = np.asarray(e.drum_temperature_c, dtype=float)
    t = 0.0
    while temps.max() < target_c:
        temps = np.asarray(model.step(temps, per_drum, e.speed_mps, e.ambient_c, dt))
        t += dt
        assert t < 7200.0
    return t * e.speed_mps


def test_constant_grade_reaches_the_limits_where_the_exact_solution_says(config):
    """6 % at 60 km/h in 10th gear: warning and fade distances from marching Eq. 11 (0.5 s)."""
    advisor = _advisor(config)
    e = estimate(config, grade=-0.06, gear=10)
    advice = advisor.advise(e)
    v = e.speed_mps
    fade = _stepped_distance_m(config, e, 10, config.drums.fade_temperature_c)
    warn = _stepped_distance_m(config, e, 10, PARAMS['warning_temperature_c'])
    assert advice.safe_distance_m == pytest.approx(fade, abs=0.5 * v)
    assert advice.time_to_warning_s * v == pytest.approx(warn, abs=0.5 * v)
    assert warn < fade


def test_stale_estimate_is_stale_within_one_second():
    """diagnostics.stale_s (0.5 s by default): STALE once the last estimate is older."""
    stale_s = PARAMS['diagnostics.stale_s']
    assert stale_s + PARAMS['status.check_period_s'] <= 1.0
    assert status.advice_status(None, None, 0, None, stale_s).level == Level.STALE
    assert status.advice_status(None, None, 0, None, stale_s, waiting_s=11.0,
                                no_speed_s=10.0) == (Level.ERROR,
                                                     'no speed: no estimate in 11.0 s',
                                                     {'advice': 0})


def test_stale_beats_the_advice_level(config):
    advice = _drive(_advisor(config), config, temps=(100.0, 300.0, 150.0))
    e = estimate(config, temps=(100.0, 300.0, 150.0))
    assert status.advice_status(advice, e, 1, 0.1, 0.5).level == Level.ERROR
    st = status.advice_status(advice, e, 1, 0.6, 0.5)
    assert st.level == Level.STALE and st.message.startswith('stale: last value 0.6 s ago')


# -- when to speak ---------------------------------------------------------------------------

def test_gear_advice_on_a_descent_where_the_service_brakes_carry_load(config):
    """Top gear on 6 % at 50 km/h: the service brakes carry load; advise the lower gear."""
    advice = _drive(_advisor(config), config, grade=-0.06, speed=50 / 3.6, gear=12)
    assert advice.speaking and advice.recommended_gear < 12
    assert advice.gear_advice == advice.recommended_gear


def test_no_advice_when_the_engaged_gear_is_the_recommended_one(config):
    first = _drive(_advisor(config), config, grade=-0.06, speed=50 / 3.6, gear=12)
    advice = _drive(_advisor(config), config, grade=-0.06, speed=50 / 3.6,
                    gear=first.recommended_gear)
    assert advice.gear_advice == 0


def test_no_advice_when_the_engine_brake_holds_the_speed(config):
    """2 % at 60 km/h in 10th: engine brake and resistances hold it, nothing to say."""
    veh = config.vehicle
    e = estimate(config, grade=-0.02, gear=10)
    assert service_power_w(config, e, 10) == 0.0  # the energy balance: no service braking
    advice = _drive(_advisor(config), config, grade=-0.02, gear=10)
    assert advice.gear_advice == 0 and not advice.speaking
    assert engine_speed_rpm(e.speed_mps, 10, veh) < veh.engine_max_rpm


def test_accelerating_on_a_level_road_never_advises(config):
    """atk_normal-like: level, 23-55 km/h in gears 2-4 of another gearbox: no advice."""
    advisor = _advisor(config)
    t = 0.0
    for speed_kmh, gear in ((23, 2), (30, 2), (35, 3), (42, 3), (48, 4), (55, 4)):
        for _ in range(30):
            t += 0.1
            advice = advisor.advise(estimate(config, grade=0.001, speed=speed_kmh / 3.6,
                                             gear=gear, acceleration_mps2=0.5, timestamp=t))
            assert advice.gear_advice == 0


def test_force_hysteresis(config):
    """Silent until the share passes speak_force_fraction; speaking until below quiet."""
    advisor = _advisor(config, **{'gear.speak_force_fraction': 0.02,
                                  'gear.quiet_force_fraction': 0.001})
    m_g = config.vehicle.mass_kg * 9.80665

    def share(grade):
        e = estimate(config, grade=grade, gear=12, speed=50 / 3.6)
        return (advisor.required_force_n(e) - advisor.engine_brake_force(e.speed_mps, 12)[0]) \
            / m_g

    grades = np.linspace(-0.01, -0.06, 51)
    mid = next(g for g in grades if 0.005 < share(g) < 0.015)
    steep = next(g for g in grades if share(g) > 0.03)
    kw = {'gear': 12, 'speed': 50 / 3.6}
    assert not _drive(advisor, config, t0=0.0, grade=mid, **kw).speaking
    assert _drive(advisor, config, t0=1.0, grade=steep, **kw).speaking
    assert _drive(advisor, config, t0=2.0, grade=mid, **kw).speaking  # still above quiet
    assert not _drive(advisor, config, t0=3.0, grade=0.0, **kw).speaking


def test_at_most_one_change_per_hold_unless_the_status_worsens(config):
    """A new gear advice waits gear.hold_s (10 s); a worse status lets it through at once."""
    advisor = _advisor(config)
    kw = {'grade': -0.04, 'gear': 12, 'temps': (40.0, 40.0, 40.0)}
    slow, fast = 50 / 3.6, 80 / 3.6
    first = _drive(advisor, config, t0=100.0, speed=slow, **kw)
    assert first.gear_advice and first.status_level == Level.OK
    # Faster: another gear is the strongest now; held for 10 s after the first advice.
    fresh = _advisor(config).advise(estimate(config, speed=fast, **kw)).recommended_gear
    assert fresh and fresh != first.gear_advice
    assert _drive(advisor, config, t0=105.0, speed=fast, **kw).gear_advice == first.gear_advice
    assert _drive(advisor, config, t0=110.1, speed=fast, **kw).gear_advice == fresh
    # Back to 50 km/h 2 s later: the slow gear is wanted again, but held ...
    held = _drive(advisor, config, t0=112.0, speed=slow, **kw)
    assert held.recommended_gear == first.gear_advice and held.gear_advice == fresh
    # ... unless the status worsens (drums near fade now: ERROR).
    worse = _drive(advisor, config, t0=113.0, speed=slow, **{**kw, 'temps': (255.0,) * 3})
    assert worse.status_level == Level.ERROR and worse.gear_advice == first.gear_advice


def test_a_followed_advice_is_no_change_at_once(config):
    advisor = _advisor(config)
    first = _drive(advisor, config, t0=100.0, grade=-0.06, speed=50 / 3.6, gear=12)
    advice = _drive(advisor, config, t0=101.0, grade=-0.06, speed=50 / 3.6,
                    gear=first.gear_advice)
    assert first.gear_advice and advice.gear_advice == 0


def test_warning_ahead_speaks_even_when_the_share_is_small(config):
    """Hot drums predicted to pass the warning limit: advice though the share is tiny."""
    advisor = _advisor(config, **{'gear.speak_force_fraction': 0.2,
                                  'gear.quiet_force_fraction': 0.2})
    advice = _drive(advisor, config, grade=-0.06, speed=50 / 3.6, gear=12,
                    temps=(195.0, 198.0, 190.0))
    assert advice.time_to_warning_s <= advice.horizon_s and advice.speaking
    assert advice.gear_advice == advice.recommended_gear


# -- status ----------------------------------------------------------------------------------

def test_status_levels_and_reasons():
    assert advice_level('drive', 100.0, 150.0, 200.0, 260.0, 300.0) == AdviceLevel(Level.OK, ())
    warn = advice_level('drive', 100.0, 210.0, 200.0, 260.0, 300.0)
    assert warn == (Level.WARN, ('drive drums reach warning 200 degC within 5 min',))
    err = advice_level('drive', 100.0, 270.0, 200.0, 260.0, 300.0)
    assert err.level == Level.ERROR and 'reach fade 260 degC' in err.message
    now = advice_level('steer', 265.0, 270.0, 200.0, 260.0, 300.0)
    assert now.message == 'steer drums 265 degC, above fade 260 degC'
    degraded = advice_level('drive', 100.0, 150.0, 200.0, 260.0, 300.0,
                            ('grade sensors (altitude, pitch) silent',))
    assert degraded == (Level.WARN, ('grade sensors (altitude, pitch) silent',))
    # temperature hysteresis: a held WARN stays until 5 K below the limit
    assert advice_level('d', 100.0, 197.0, 200.0, 260.0, 300.0, (), Level.WARN, 5.0).level \
        == Level.WARN
    assert advice_level('d', 100.0, 194.0, 200.0, 260.0, 300.0, (), Level.WARN, 5.0).level \
        == Level.OK


def test_level_hysteresis_in_time():
    h = LevelHysteresis(10.0)
    ok, warn = AdviceLevel(Level.OK, ()), AdviceLevel(Level.WARN, ('w',))
    err = AdviceLevel(Level.ERROR, ('e',))
    assert h.update(0.0, ok) == ok
    assert h.update(1.0, warn) == warn and h.worsened_since(0.5)
    assert h.update(2.0, ok) == warn  # held
    assert h.update(11.0, ok) == ok  # 10 s without a WARN proposed
    assert h.update(12.0, err) == err and h.worsened_since(11.5)
    assert h.update(15.0, warn) == err
    assert h.update(22.5, ok) == warn  # the WARN of 15 s is within the last 10 s
    assert h.update(25.5, ok) == ok and not h.worsened_since(12.5)


def test_degraded_inputs_warn_with_their_reason(config):
    advice = _drive(_advisor(config), config, grade=0.0, grade_outage=True,
                    ambient_known=False)
    assert advice.status_level == Level.WARN
    assert 'grade sensors (altitude, pitch) silent' in advice.status_message
    assert 'ambient temperature not received' in advice.status_message
    # the gear unknown (neutral, or no SPN 523 and no ratio match) longer than a shift
    advisor = _advisor(config)
    shifting = _drive(advisor, config, t0=0.0, n=40, grade=0.0, gear=None)  # 4 s
    assert shifting.status_level == Level.OK
    unknown = _drive(advisor, config, t0=4.0, n=20, grade=0.0, gear=None)
    assert unknown.status_level == Level.WARN and 'engaged gear unknown' in \
        unknown.status_message


def test_the_status_falls_only_after_the_hold(config):
    advisor = _advisor(config)
    hot = _drive(advisor, config, t0=0.0, grade=-0.06, temps=(230.0, 230.0, 230.0))
    assert hot.status_level == Level.ERROR
    cool = _drive(advisor, config, t0=5.0, grade=0.0, temps=(100.0, 100.0, 100.0))
    assert cool.status_level == Level.ERROR
    cool = _drive(advisor, config, t0=10.5, grade=0.0, temps=(100.0, 100.0, 100.0))
    assert cool.status_level == Level.OK


# -- maximum safe speed ----------------------------------------------------------------------

def _horizon_temp_c(config, e, speed, temps, power_std_w=0.0, k=0.0):
    """Eq. 11 after horizon_s at ``speed`` in the strongest braking gear there (by hand)."""
    veh, model = config.vehicle, PaperDrumModel(config)
    best = 0.0
    for gear in range(1, veh.gear_count + 1):
        rpm = engine_speed_rpm(speed, gear, veh)
        if veh.engine_idle_rpm <= rpm <= veh.engine_max_rpm:
            best = max(best, engine_brake_force_n(speed, gear, veh).force_n)
    e2 = dataclasses.replace(e, speed_mps=speed)
    advisor = Advisor(config)
    service = max(advisor.required_force_n(e2) - best, 0.0)
    power = service * speed + k * power_std_w
    per_drum = np.asarray(drum_power_split_w(power, config.drums))
    return np.asarray(model.step(np.asarray(temps), per_drum, speed, e.ambient_c,
                                 PARAMS['horizon_s']))


def test_max_safe_speed_is_the_highest_speed_below_the_warning_limit(config):
    """At the nominal maximum the groups end the horizon below 200 degC; one step up, not."""
    e = estimate(config, grade=-0.07, temps=(120.0, 110.0, 100.0))
    advice = _advisor(config).advise(e)
    v = advice.max_safe_speed_nominal_mps
    warning = PARAMS['warning_temperature_c']
    assert PARAMS['min_speed_mps'] < v < PARAMS['max_speed.ceiling_mps']
    assert _horizon_temp_c(config, e, v, e.drum_temperature_c).max() < warning
    above = np.arange(v + PARAMS['max_speed.step_mps'], PARAMS['max_speed.ceiling_mps'] + 1e-9,
                      PARAMS['max_speed.step_mps'])
    assert all(_horizon_temp_c(config, e, s, e.drum_temperature_c).max() >= warning
               for s in above)
    # with zero uncertainty the conservative speed is the nominal one
    assert advice.max_safe_speed_mps == v
    assert advice.max_safe_speed_gear is not None


def test_max_safe_speed_falls_with_uncertainty_heat_and_grade(config):
    base = _advisor(config).advise(estimate(config, grade=-0.07))
    unsure = _advisor(config).advise(estimate(config, grade=-0.07, grade_std=0.01))
    hot = _advisor(config).advise(estimate(config, grade=-0.07, temps=(180.0, 170.0, 160.0)))
    steep = _advisor(config).advise(estimate(config, grade=-0.10))
    assert unsure.max_safe_speed_mps < unsure.max_safe_speed_nominal_mps
    assert unsure.max_safe_speed_nominal_mps == base.max_safe_speed_nominal_mps
    assert hot.max_safe_speed_mps < base.max_safe_speed_mps
    assert steep.max_safe_speed_mps < base.max_safe_speed_mps


def test_gsrs_second_opinion_is_the_gsrs_check(config):
    """GSRS weight-specific speed: passes T_f + T_e <= T_max at it, fails one step above."""
    e = estimate(config, grade=-0.06, temps=(120.0, 110.0, 100.0))
    advice = _advisor(config).advise(e)
    v = advice.gsrs_safe_speed_mps
    coeffs = config.gsrs
    w_lb = e.mass_kg * gsrs.LB_PER_KG

    def passes(speed):
        mph = speed * gsrs.MPH_PER_MPS
        length = speed * PARAMS['horizon_s'] / gsrs.M_PER_MILE
        return gsrs.check_descent([(0.06, length)], w_lb, mph, float(gsrs.c_to_f(120.0)),
                                  float(gsrs.c_to_f(e.ambient_c)), coeffs).passes

    assert PARAMS['min_speed_mps'] < v < PARAMS['max_speed.ceiling_mps']
    assert passes(v) and not passes(v + PARAMS['max_speed.step_mps'])


def test_warning_must_be_below_fade(config):
    with pytest.raises(ConfigError) as err:
        _advisor(config, warning_temperature_c=260.0)
    assert "parameter 'warning_temperature_c'" in str(err.value)
    with pytest.raises(ConfigError) as err:
        _advisor(config, **{'gear.quiet_force_fraction': 0.01,
                            'gear.speak_force_fraction': 0.005})
    assert "parameter 'gear.quiet_force_fraction'" in str(err.value)


def test_advice_row_carries_the_new_columns(config):
    row = _advisor(config).advise(estimate(config)).row()
    assert {'gear_advice', 'max_safe_speed_mps', 'max_safe_speed_nominal_mps',
            'gsrs_safe_speed_mps', 'status_level', 'time_to_warning_s',
            'gearbox_disagrees'} <= set(row)
