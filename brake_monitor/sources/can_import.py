# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
python-can without asammdf and pandas unless an ``.mf4`` file is read.

``import can`` (python-can 4.x) imports ``can.io.mf4``, which imports asammdf and through it
pandas when they are installed: about 50 MB in every process that opens a live bus (issue 11).
:func:`import_can` imports python-can with asammdf hidden, so ``can.io.mf4`` records it as
missing; ``import_can(mf4=True)`` (the MF4 log reader) reloads ``can.io.mf4`` with asammdf when
it was hidden before, so MF4 reading still works in the same process.
"""

import importlib
import sys
from types import ModuleType

_HIDDEN = 'asammdf'


def import_can(mf4: bool = False) -> ModuleType:
    """Return the ``can`` module; asammdf is imported only when ``mf4`` is True."""
    if 'can' not in sys.modules and not mf4 and _HIDDEN not in sys.modules:
        sys.modules[_HIDDEN] = None  # type: ignore[assignment]  # import asammdf -> ImportError
        try:
            importlib.import_module('can')
        finally:
            if sys.modules.get(_HIDDEN, ...) is None:
                del sys.modules[_HIDDEN]
    can = importlib.import_module('can')
    if mf4:
        mf4_module = sys.modules.get('can.io.mf4')
        if mf4_module is not None and getattr(mf4_module, 'asammdf', None) is None:
            importlib.reload(mf4_module)  # asammdf now visible (if installed)
    return can
