import sys

from sng.log.cli import main

sys.exit(main())
