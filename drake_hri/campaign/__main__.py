"""``python -m drake_hri.campaign sweep CAMPAIGN ...`` (the same as ``drake-hri sweep``)."""

import sys

from drake_hri.campaign.command import main

if __name__ == "__main__":
    sys.exit(main())
