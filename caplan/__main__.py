"""``python -m caplan`` is the ``caplan`` command."""

import sys

from caplan.cli import main

sys.exit(main())
