"""`python -m autopilot` is `treehop-autopilot`."""

import sys

from autopilot.main import main

sys.exit(main())
