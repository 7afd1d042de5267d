"""``python -m tethersat``: the command line (tethersat.cli)."""

import sys

from .cli import main

if __name__ == "__main__":  # not when imported (the docs' API inspection imports every module)
    sys.exit(main())
