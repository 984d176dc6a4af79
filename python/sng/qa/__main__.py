"""``python -m sng.qa``: the ``sng-qa`` command line (``sng.qa.cli``)."""

import sys

from sng.qa.cli import main

sys.exit(main())
