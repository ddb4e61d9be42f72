"""``python -m viability.lab.campaign [OPTIONS]``: the ``viability campaign`` command itself."""

import sys

from viability.cli.main import main

if __name__ == "__main__":  # pragma: no cover - the long campaign, run by hand
    main(["campaign", *sys.argv[1:]])
