"""``python -m pliant.cli``: the command line (the same as ``pliant`` and ``python -m pliant``)."""

import sys

from pliant.cli import main

if __name__ == "__main__":
    sys.exit(main())
