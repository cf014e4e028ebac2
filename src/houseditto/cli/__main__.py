"""``python -m houseditto.cli``."""

import sys

from houseditto.cli import main

sys.exit(main())
