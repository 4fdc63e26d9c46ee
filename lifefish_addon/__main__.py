"""``python -m lifefish_addon ARGS``: the LifeFish command line (see cli.py)."""

import os
import sys

from .cli import main

code = main(sys.argv[1:])
if "bpy" in sys.modules:
    # bpy 4.2 crashes and 4.5 deadlocks in its exit-time destructors when
    # anything is left registered: end the process here, output flushed.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
sys.exit(code)
