"""Run the command line as ``python -m tbmap``."""

from __future__ import annotations

import sys

from tbmap.cli import main

sys.exit(main())
