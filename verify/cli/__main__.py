"""``python -m verify.cli``: the ``verify`` command."""

import sys

from verify.cli.entry import main

sys.exit(main())
