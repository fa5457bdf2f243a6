"""``python -m analysis.campaign``: see :mod:`analysis.campaign.cli`."""

import sys

from analysis.campaign.cli import main

sys.exit(main())
