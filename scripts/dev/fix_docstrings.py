#!/usr/bin/env python3
"""
Rewrite multi-line docstrings to the ROS 2 (ament_pep257, D213) layout.

The summary moves to the line after the opening quotes. Usage: fix_docstrings.py FILE...
"""

import re
import sys

OPEN = re.compile(r'^(\s*)(r?""")(\S.*)$')

for name in sys.argv[1:]:
    lines = open(name).read().split('\n')
    out = []
    for line in lines:
        match = OPEN.match(line)
        if match and '"""' not in match.group(3):
            indent, quotes, text = match.groups()
            out.extend([indent + quotes, indent + text])
        else:
            out.append(line)
    open(name, 'w').write('\n'.join(out))
