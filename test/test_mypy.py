# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Static type check: mypy on the typed modules (``files`` of ``[mypy]`` in setup.cfg)."""

from pathlib import Path

from mypy import api
import pytest

ROOT = Path(__file__).resolve().parent.parent
CONFIG = str(ROOT / 'setup.cfg')


def _mypy(monkeypatch, *args):
    """Run mypy in-process from the package root (setup.cfg's ``files`` are relative)."""
    monkeypatch.chdir(ROOT)
    stdout, stderr, status = api.run(['--config-file', CONFIG, *args])
    return stdout + stderr, status


@pytest.mark.linter
def test_mypy(monkeypatch):
    report, status = _mypy(monkeypatch)
    assert status == 0, f'mypy found problems:\n{report}'
    assert 'Success' in report, report


MISUSES = {
    # round 1: frames and the decoder
    'frames_and_decoder': (
        'from brake_monitor.frames import CanFrame\n'
        'from brake_monitor.j1939.decoder import J1939Decoder\n'
        "CanFrame(0.0, 1, True, b'', dlc='8')\n"
        "J1939Decoder().decode(b'')\n",
        ['misuse.py:3: error: Argument "dlc" to "CanFrame" has incompatible type "str"; '
         'expected "int | None"',
         'misuse.py:4: error: Argument 1 has incompatible type "bytes"; expected "CanFrame"']),
    # round 2: sources and settings; Config's optional groups must be checked
    'sources_and_settings': (
        'from brake_monitor.settings.model import load_config\n'
        'from brake_monitor.sources.replay import PacedReplay\n'
        'config = load_config()\n'
        "PacedReplay([], speed='fast')\n"
        'config.thermal.heat_fraction\n',
        ['misuse.py:4: error: Argument "speed" to "PacedReplay" has incompatible type '
         '"str"; expected "float"',
         'misuse.py:5: error: Item "None" of "ThermalCalibration | None" has no attribute '
         '"heat_fraction"']),
    # round 3: Estimate.gear and Advice.recommended_gear may be None; a DrumEstimator takes a
    # DrumInputs
    'estimate_and_advice': (
        'from brake_monitor.advice.advisor import Advice\n'
        'from brake_monitor.estimation.drums import DrumEstimator\n'
        'from brake_monitor.estimation.estimator import Estimate\n'
        'def f(e: Estimate, a: Advice, d: DrumEstimator) -> int:\n'
        '    d.set_inputs(e)\n'
        '    return e.gear + a.recommended_gear\n',
        ['misuse.py:5: error: Argument 1 to "set_inputs" of "DrumEstimator" has '
         'incompatible type "Estimate"; expected "DrumInputs"',
         'misuse.py:6: error: Unsupported operand types for + ("int" and "None")',
         'misuse.py:6: error: Unsupported left operand type for + ("None")',
         'misuse.py:6: error: Unsupported operand types for + ("None" and "int")']),
}


@pytest.mark.linter
@pytest.mark.parametrize('case', sorted(MISUSES))
def test_mypy_reports_a_misuse_of_the_typed_api(monkeypatch, tmp_path, case):
    # the check has teeth: wrong argument types for the typed API are errors
    code, errors = MISUSES[case]
    misuse = tmp_path / 'misuse.py'
    misuse.write_text(code)
    report, status = _mypy(monkeypatch, str(misuse))
    assert status == 1, report
    for error in errors:
        assert error in report, report
    assert f'Found {len(errors)} errors' in report, report
