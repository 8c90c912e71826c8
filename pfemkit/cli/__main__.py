"""``python -m pfemkit.cli``, the same as ``pfemkit``."""

import sys

from . import main

sys.exit(main())
