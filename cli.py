"""Run modaltool from a checkout: ``python cli.py <command>`` == ``modaltool <command>``."""

import sys

from modaltool.cli import main

if __name__ == "__main__":
    sys.exit(main())
