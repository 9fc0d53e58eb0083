"""`python -m gcs` is `treehop-gcs` without `sweep`, which the sweep package adds (`python -m sweep` has it all)."""

import sys

from gcs.cli import main

sys.exit(main())
