"""``python -m motorsynergy`` is the same as the ``motorsynergy`` command."""

import sys

from motorsynergy.cli import main

sys.exit(main())
