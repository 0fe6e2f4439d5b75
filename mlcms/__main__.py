"""``python -m mlcms``: the same as the ``mlcms`` command."""

import sys

from mlcms.cli import main

sys.exit(main())
