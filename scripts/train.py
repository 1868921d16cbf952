"""Train an SB3 agent into a run directory: the command line of :mod:`agents.cli.train` (``--help``)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
from agents.cli.train import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
