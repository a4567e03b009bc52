"""``python -m orchestrator.cli``: the ctt command."""

import sys

from orchestrator.cli.main import main

sys.exit(main())
