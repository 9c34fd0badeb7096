"""``python -m lamella``: the command line."""

import sys

from lamella.cli import main

sys.exit(main())
