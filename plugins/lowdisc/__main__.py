"""``python -m lowdisc``: the same command as ``lowdisc`` (see lowdisc.cli)."""

import sys

from .cli import main

sys.exit(main())
