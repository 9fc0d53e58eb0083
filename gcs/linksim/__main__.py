import sys

from gcs.linksim.cli import main

sys.exit(main())
