"""Command-line entry points (console scripts and scripts/*.py)."""
