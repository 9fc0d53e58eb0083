"""`python -m gcs` is `treehop-gcs`."""

import sys

from gcs.cli import main

sys.exit(main())
