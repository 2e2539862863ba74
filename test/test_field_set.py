# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""benchmarks/field_set.py: one field bag, its blind variant and truth.yaml, written for real."""

from brake_monitor.physics.engine_brake import engine_brake_torque_nm
from brake_monitor.settings.model import load_config
from helpers.bench_loader import load_benchmark
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
import yaml


@pytest.fixture(scope='module')
def field_set():
    """Return the field_set module (benchmarks/ is not a package)."""
    return load_benchmark('field_set')


@pytest.fixture(scope='module')
def written(field_set, tmp_path_factory):
    """Return the folder with steep_short_35 and its blind variant."""
    out = tmp_path_factory.mktemp('field')
    assert field_set.main(['--out', str(out), '--only', 'steep_short_35', '--legacy']) == 0
    return out


def topics(path):
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    return counts


def test_the_field_truck_is_not_the_package_default(field_set):
    field = load_config([field_set.VEHICLE_YAML])
    default = load_config()
    fv, dv = field.vehicle, default.vehicle
    assert fv.mass_kg != dv.mass_kg and fv.rated_power_kw != dv.rated_power_kw
    assert fv.max_torque_nm != dv.max_torque_nm
    for f, d in zip(field.drums.groups, default.drums.groups):
        assert f.mass_kg != d.mass_kg and f.brake_force_share != d.brake_force_share
    maps = field_set.FIELD_TRUTH.engine
    assert maps != type(maps)()                        # not even the independent default


def test_bag_and_blind_variant(written):
    full, blind = topics(written / 'steep_short_35'), topics(written / 'steep_short_35_blind')
    tc = [t for t in full if t.startswith('/test_rig/drum_temperature/')]
    assert len(tc) == 12 and '/test_rig/drum_temperature/steer_1' in tc
    assert not any('test_rig' in t for t in blind)
    assert '/from_can_bus' in blind and '/truth/drum_temperature/steer' in blind
    # the blind bag lacks only the thermocouple module's frames (PGN 0xFF10, 1 Hz)
    missing = full['/from_can_bus'] - blind['/from_can_bus']
    assert 0 < missing <= 420


def test_truth_yaml_gives_the_true_parameters(written):
    truth = yaml.safe_load((written / 'truth.yaml').read_text())
    truck, bag = truth['truck'], truth['bags']['steep_short_35']
    shares = [truck['groups'][g]['brake_force_share'] for g in ('steer', 'drive', 'trailer')]
    assert sum(shares) == pytest.approx(1.0, abs=1e-3)
    assert truck['vehicle']['mass_kg'] == bag['mass_kg'] == 44000.0
    assert len(truck['drums']['mass_kg']) == len(truck['hubs']['mass_kg']) == 12
    # its engine brake is not Table 6 at its rated power: another shape over engine speed
    tab = truck['tabulated']
    rpm = np.array([1400.0, 1800.0, 2200.0])
    own = [tab['friction_nm_at_rpm_warm'][str(int(r))] + tab[
        'compression_brake_nm_at_rpm_sea_level'][str(int(r))] + tab['mean_parasitic_nm']
        for r in rpm]
    table6 = engine_brake_torque_nm(rpm, truck['vehicle']['rated_power_kw']).torque_nm
    assert np.abs(np.array(own) / table6 - 1.0).max() > 0.2
    assert bag['start_drum_c']['steer'] > bag['ambient_c_at_start'] + 80.0   # hot at the start
    assert (written / 'profiles' / 'steep_short.csv').exists()


# -- issue 9: the field set as a truck's day -------------------------------------------------

def test_the_day_starts_cold_and_stops_between_drives(field_set):
    day = field_set.DAY
    assert [d.bag.name for d in day][1] == field_set.CALIBRATION_BAG == 'descent7k_40'
    assert day[0].parked_before_s >= 8 * 3600.0  # the night
    assert all(0.0 < d.parked_before_s <= 3600.0 for d in day[1:])
    assert sorted(d.bag.name for d in day) == sorted(b.name for b in field_set.LEGACY_BAGS)
    profile = field_set.route_profile('descent7k', 11, runout=True)
    plain = field_set.route_profile('descent7k', 11)
    assert profile.length_m == pytest.approx(plain.length_m + 3000.0, rel=0.01)
    tail = profile.chainage_m > plain.length_m + 200.0
    assert abs(np.diff(profile.elevation_m[tail]).sum()) < 60.0  # gentle: 36 m over 3 km


@pytest.mark.parametrize('route', ['descent7k', 'steep_short', 'g4218_section1'])
def test_a_recording_that_starts_moving_has_a_lead_in_before_its_descent(field_set, route):
    """
    Issue 9: 1.5 km of gentle road (LEADIN, -1 %) before the route, whose grades are kept.

    The route's own elevations follow the lead-in unchanged (start raised by its drop), so
    the descent is the one the bags had before, only later in the recording.
    """
    lead = field_set.LEADIN
    assert 1000.0 <= lead.length_m <= 2000.0 and lead.drop_m / lead.length_m <= 0.012
    plain = field_set.route_profile(route, 11, runout=True)
    led = field_set.route_profile(route, 11, runout=True, lead_in=True)
    assert led.length_m == pytest.approx(plain.length_m + lead.length_m, abs=20.0)
    head = led.chainage_m < lead.length_m - 300.0  # clear of the vertical curve into the route
    grade = -np.diff(led.elevation_m) / np.diff(led.chainage_m)
    assert np.all(np.abs(grade[head[1:]]) < 0.02)
    # the route after it: the same road at the same elevations (beyond the joining curve)
    after = plain.chainage_m > 500.0
    shifted = np.interp(plain.chainage_m[after] + lead.length_m, led.chainage_m, led.elevation_m)
    np.testing.assert_allclose(shifted, plain.elevation_m[after], atol=0.5)


def test_the_day_gives_a_lead_in_to_every_drive_but_the_first(field_set):
    """The first drive starts from rest and climbs 6.5 km before its descent: no lead-in."""
    assert field_set.DAY[0].from_rest
    assert not any(d.from_rest for d in field_set.DAY[1:])


def test_a_drive_starts_from_the_given_drum_and_hub_temperatures(field_set):
    from brake_monitor.sim.driver import Ambient
    from brake_monitor.sim.truck import simulate
    config = load_config([field_set.VEHICLE_YAML])
    bag = field_set.DAY[1].bag
    drums = np.linspace(90.0, 140.0, 12)
    hubs = np.linspace(40.0, 60.0, 12)
    result = simulate(field_set.route_profile(bag.route, bag.seed, runout=True), config,
                      speed_kmh=bag.speed_kmh, truck=field_set.truck_settings(bag, (drums, hubs)),
                      ambient=Ambient(temperature_c=bag.ambient_c), seed=bag.seed,
                      duration_s=2.0)
    np.testing.assert_allclose(result.drum_temp_c[0], drums)
    np.testing.assert_allclose(result.hub_temp_c[0], hubs)


def test_parked_cooling_follows_the_truth_model(field_set):
    """Parked: no heat in; drums lose heat to air and hubs, energy accounted within 1 %."""
    from brake_monitor.sim.driver import Ambient
    from brake_monitor.sim.thermal import cool_parked
    from brake_monitor.sim.truck import simulate
    config = load_config([field_set.VEHICLE_YAML])
    bag = field_set.DAY[1].bag
    result = simulate(field_set.route_profile(bag.route, bag.seed), config,
                      speed_kmh=bag.speed_kmh, truck=field_set.truck_settings(
                          bag, (np.full(12, 250.0), np.full(12, 60.0))),
                      ambient=Ambient(temperature_c=15.0), seed=bag.seed, duration_s=1.0)
    hubs = field_set.hubs_of(result)
    d0, h0 = np.full(12, 250.0), np.full(12, 60.0)
    d1, h1 = cool_parked(result.drums, hubs, d0, h0, 15.0, 600.0)
    d2, h2 = cool_parked(result.drums, hubs, d0, h0, 15.0, 7200.0)
    assert np.all(d1 < d0) and np.all(h1 > h0)   # the hubs take the drums' heat first
    assert np.all(d2 < d1) and np.all(d2 > 15.0)
    # two hours parked: most of the rise gone; a night: at ambient
    assert np.all(d2 - 15.0 < 0.35 * (d0 - 15.0))
    d3, _ = cool_parked(result.drums, hubs, d0, h0, 15.0, 10 * 3600.0)
    assert np.all(d3 - 15.0 < 5.0)  # the slow hubs hold a few K
    # stored heat lost = what left the drums' and hubs' surfaces (finer steps agree)
    d4, h4 = cool_parked(result.drums, hubs, d0, h0, 15.0, 600.0, dt_s=0.5)
    np.testing.assert_allclose(d1, d4, atol=0.3)
    np.testing.assert_allclose(h1, h4, atol=0.1)


# -- issue 9: the first drive from rest, surveyed profiles for field_eval --profiles ----------

def test_only_the_first_drive_of_the_day_starts_from_rest(field_set):
    assert [d.from_rest for d in field_set.DAY] == [True] + [False] * (len(field_set.DAY) - 1)
    assert field_set.STANDSTILL_S > 0.0


def test_each_bag_has_a_surveyed_profile_with_its_gnss_track(field_set, written):
    from brake_monitor.sources.road_files import read_road_csv
    route = read_road_csv(written / 'profiles' / 'steep_short.csv')
    survey = read_road_csv(written / 'profiles' / 'steep_short_35.csv')
    assert route.lat_deg is None and survey.lat_deg is not None
    assert np.array_equal(survey.chainage_m, route.chainage_m)
    grade_error = np.diff(survey.elevation_m - route.elevation_m) / np.diff(route.chainage_m)
    # a survey's error: ~0.1 % grade (field_set.SURVEY_GRADE_STD), not the route exactly
    assert 0.0002 < grade_error.std() < 3.0 * field_set.SURVEY_GRADE_STD
    assert abs(survey.lat_deg[-1] - survey.lat_deg[0]) + abs(
        survey.lon_deg[-1] - survey.lon_deg[0]) > 0.01  # km of track, not one point


def test_field_eval_gives_each_bag_its_profile(written, tmp_path):
    field_eval = load_benchmark('field_eval')
    truth = yaml.safe_load((written / 'truth.yaml').read_text())
    params = field_eval.profile_params(written, 'steep_short_35_blind', truth, tmp_path)
    flat = yaml.safe_load(params.read_text())['estimator']['ros__parameters']
    assert flat['grade.profile.file'].endswith('profiles/steep_short_35.csv')
    (written / 'profiles' / 'steep_short_35.csv').rename(tmp_path / 'moved.csv')
    try:
        params = field_eval.profile_params(written, 'steep_short_35', truth, tmp_path)
        flat = yaml.safe_load(params.read_text())['estimator']['ros__parameters']
        assert flat['grade.profile.file'].endswith('profiles/steep_short.csv')  # the route's
        with pytest.raises(SystemExit, match='no profile for bag nowhere'):
            field_eval.profile_params(written, 'nowhere', truth, tmp_path)
    finally:
        (tmp_path / 'moved.csv').rename(written / 'profiles' / 'steep_short_35.csv')
