import sys

from skinbake.cli import main

sys.exit(main())
