# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Developer aid: move multi-line docstring summaries to the second line (pep257 D213).

ament_pep257 enforces D213 (the rclpy style). Usage: python scripts/fix_docstrings.py FILE...
Only lines that open a triple-quoted string standing alone as a statement are touched.
"""

import re
import sys

OPEN = re.compile(r'^(\s*)(r?""")(\S.*)$')


def fix(text):
    """Return ``text`` with each multi-line docstring's summary moved to its second line."""
    out = []
    for line in text.splitlines(keepends=True):
        m = OPEN.match(line)
        if m and '"""' not in m.group(3):
            out.append(f'{m.group(1)}{m.group(2)}\n{m.group(1)}{m.group(3)}\n')
        else:
            out.append(line)
    return ''.join(out)


if __name__ == '__main__':
    for name in sys.argv[1:]:
        with open(name) as f:
            old = f.read()
        new = fix(old)
        if new != old:
            with open(name, 'w') as f:
                f.write(new)
