"""``python -m ballbot.cli …``: the ``ballbot`` console script."""

import sys

from ballbot.cli.entry import main

sys.exit(main())
