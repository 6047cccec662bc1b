import sys

from openmm_mpc.cli import main

sys.exit(main())
