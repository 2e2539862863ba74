# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Drum state that survives restarts: the drum filter's state written to a file and read back.

A monitor on a truck runs all day; when the vehicle computer restarts mid-descent it must not
forget hot drums. The estimator writes its drum filter state (:class:`DrumState`) to
``drum_state.file`` (JSON, written whole or not at all: a temporary file in the same folder,
fsync, ``os.replace``) and, at start, reads it back, checks it (:func:`refusal`) and propagates
it over the time it was off with the thermal model at zero brake power and the current
ambient (:meth:`~brake_monitor.estimation.drums.DrumEstimator.restore`).

The format is generic: the filter's state vector with one name per state (``T.<group>``,
``share.<group>``, ``force_error_n``, ``cooling_eps``, and whatever a model adds, e.g. hub
nodes), its mean and covariance. A reader takes the states it knows by name and gives the
others their prior, so a model with more states needs no format change; a state of another
thermal model or drum layout is refused (its numbers mean something else).

Time: ``stamp_s`` is the *measurement time* of the state (the stamp of the last estimate: the
bus receive time on a truck, which is wall-clock time; the recording's time in a replay), and
the gap is the first measurement time of the next run minus it. ``written_utc`` (wall clock)
is for people only.
"""

from dataclasses import dataclass, field
from datetime import datetime, timezone
import json
import math
import os
from pathlib import Path
import tempfile
from typing import Any, Optional, Union

from brake_monitor.errors import InputError
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

FORMAT = 'brake_monitor.drum_state'
VERSION = 1
#: A stamp this far ahead of the first measurement is still "now" (clock resolution, s).
FUTURE_TOLERANCE_S = 1.0

#: Which initial drum state an estimate started from (CSV column ``drum_initial_state``).
INITIAL_STATES = ('none', 'state', 'warm_prior', 'cold_prior')

PathLike = Union[str, 'os.PathLike[str]']


@dataclass(frozen=True)
class DrumStateParams(ParameterGroup):
    """State file and initial prior of the drum filter (node ``estimator``, ``drum_state.*``)."""

    NODE = 'estimator'
    PREFIX = 'drum_state.'

    file: str
    period_s: float
    max_age_s: float
    warm_prior_offset_c: float
    warm_prior_std_c: float
    cold_max_speed_mps: float


@dataclass
class DrumState:
    """
    One drum filter state, as written to and read from a state file.

    ``state_names`` name the entries of ``mean`` and the rows/columns of ``covariance``
    (SI units: deg C, fractions, N). ``groups`` are the drum groups in order; ``vin`` the
    vehicle's VIN (VI PGN 65260, SPN 237; '' unknown).
    """

    model: str
    groups: tuple[str, ...]
    state_names: tuple[str, ...]
    mean: NDArray[np.float64]
    covariance: NDArray[np.float64]
    ambient_c: float
    stamp_s: float
    vin: str = ''
    written_utc: str = ''
    extra: dict[str, Any] = field(default_factory=dict)

    def temperatures_c(self) -> dict[str, tuple[float, float]]:
        """Return ``{group: (temperature, std)}`` of the state (deg C)."""
        out = {}
        for g in self.groups:
            i = self.state_names.index(f'T.{g}')
            out[g] = (float(self.mean[i]), math.sqrt(max(float(self.covariance[i, i]), 0.0)))
        return out

    def as_dict(self) -> dict[str, Any]:
        """Return the JSON document of the state."""
        return {'format': FORMAT, 'version': VERSION, 'model': self.model,
                'groups': list(self.groups), 'vin': self.vin, 'stamp_s': self.stamp_s,
                'clock': 'measurement time (bus receive time; the recording in a replay)',
                'written_utc': self.written_utc or datetime.now(timezone.utc).isoformat(
                    timespec='seconds'),
                'ambient_c': self.ambient_c, 'state_names': list(self.state_names),
                'mean': [float(x) for x in self.mean],
                'covariance': [[float(x) for x in row] for row in self.covariance],
                **({'extra': self.extra} if self.extra else {})}


def write_state(path: PathLike, state: DrumState) -> None:
    """Write ``state`` to ``path`` atomically (temporary file, fsync, rename); else InputError."""
    target = Path(path)
    text = json.dumps(state.as_dict(), indent=1) + '\n'
    folder = target.parent if str(target.parent) else Path('.')
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f'.{target.name}.', suffix='.tmp', dir=folder)
        try:
            with os.fdopen(fd, 'w', encoding='utf-8') as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError as err:
        raise InputError(f'{target}: cannot write the drum state: '
                         f'{err.strerror or err}') from None


def read_state(path: PathLike) -> DrumState:
    """Read a state file; InputError naming the file and what is wrong with it."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding='utf-8'))
    except FileNotFoundError:
        raise InputError(f'{p}: drum state file not found') from None
    except OSError as err:
        raise InputError(f'{p}: cannot read the drum state: {err.strerror or err}') from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f'{p}: not a drum state file (invalid JSON: {err})') from None
    try:
        return _parse(doc)
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(f'{p}: not a usable drum state file: {err}') from None


def _parse(doc: Any) -> DrumState:
    """Return the DrumState of a JSON document; ValueError/KeyError/TypeError if malformed."""
    if not isinstance(doc, dict) or doc.get('format') != FORMAT:
        raise ValueError(f"no 'format: {FORMAT}'")
    if int(doc.get('version', 0)) > VERSION:
        raise ValueError(f'format version {doc["version"]} is newer than {VERSION}')
    names = tuple(str(n) for n in doc['state_names'])
    mean = np.asarray(doc['mean'], dtype=float)
    cov = np.asarray(doc['covariance'], dtype=float)
    n = len(names)
    if len(set(names)) != n:
        raise ValueError('state_names repeat a name')
    if mean.shape != (n,) or cov.shape != (n, n):
        raise ValueError(f'{n} state names but mean {mean.shape} and covariance {cov.shape}')
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
        raise ValueError('non-finite mean or covariance')
    if not np.allclose(cov, cov.T, atol=1e-9 * max(1.0, float(np.abs(cov).max(initial=0.0)))):
        raise ValueError('covariance not symmetric')
    if n and float(np.linalg.eigvalsh(0.5 * (cov + cov.T)).min()) < -1e-9 * max(
            1.0, float(np.abs(cov).max())):
        raise ValueError('covariance not positive semi-definite')
    groups = tuple(str(g) for g in doc['groups'])
    missing = [g for g in groups if f'T.{g}' not in names]
    if missing:
        raise ValueError(f'no state T.{missing[0]}')
    stamp = float(doc['stamp_s'])
    ambient = float(doc['ambient_c'])
    if not (math.isfinite(stamp) and math.isfinite(ambient)):
        raise ValueError('non-finite stamp_s or ambient_c')
    return DrumState(model=str(doc['model']), groups=groups, state_names=names, mean=mean,
                     covariance=0.5 * (cov + cov.T), ambient_c=ambient, stamp_s=stamp,
                     vin=str(doc.get('vin') or ''), written_utc=str(doc.get('written_utc', '')),
                     extra=dict(doc.get('extra') or {}))


def refusal(state: DrumState, model: str, groups: tuple[str, ...], vin: str, time_s: float,
            max_age_s: float) -> Optional[str]:
    """
    Return why ``state`` cannot start a run at measurement time ``time_s`` (None: usable).

    Refused: another thermal model or drum groups, another vehicle (both VINs known and
    different), a stamp in the future (beyond :data:`FUTURE_TOLERANCE_S`), or older than
    ``max_age_s`` (``drum_state.max_age_s``).
    """
    if state.model != model:
        return f"state of thermal model '{state.model}', the estimator runs '{model}'"
    if tuple(state.groups) != tuple(groups):
        return (f'state of drum groups {", ".join(state.groups)}, the estimator has '
                f'{", ".join(groups)}')
    if state.vin and vin and state.vin != vin:
        return f'state of vehicle VIN {state.vin}, this vehicle is VIN {vin}'
    age = time_s - state.stamp_s
    if age < -FUTURE_TOLERANCE_S:
        return f'state stamped {-age:.1f} s in the future of the first measurement'
    if age > max_age_s:
        return (f'state {age / 3600.0:.1f} h old, older than drum_state.max_age_s '
                f'{max_age_s / 3600.0:.1f} h')
    return None
