"""``python -m lsd``: the ``lsd`` command."""

import sys

from lsd.cli import main

sys.exit(main())
