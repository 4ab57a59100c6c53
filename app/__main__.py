"""``python -m app``: the same as the ``robotol`` command."""

import sys

from app.cli import main

sys.exit(main())
