"""``python -m ocp.cli``: the ``semiactive`` command."""
import sys

from ocp.cli import main

sys.exit(main())
