import sys

from pma_gym.cli import main

sys.exit(main())
