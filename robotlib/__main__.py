"""`python -m robotlib` is the `robotlib` command."""

import sys

from robotlib.cli import main

sys.exit(main())
