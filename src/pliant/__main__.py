"""``python -m pliant``: the command line (:mod:`pliant.cli`)."""

import sys

from pliant.cli import main

if __name__ == "__main__":
    sys.exit(main())
