"""``python -m pmstiff`` is the ``pmstiff`` command."""

import sys

from .cli import main

sys.exit(main())
