"""``python -m lifefish_addon ARGS``: the LifeFish command line (see cli.py)."""

import sys

from .cli import main

sys.exit(main(sys.argv[1:]))
