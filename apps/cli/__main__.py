"""``python -m apps.cli``: the same as the ``place-by-touch`` command."""

import sys

from apps.cli import main

sys.exit(main())
