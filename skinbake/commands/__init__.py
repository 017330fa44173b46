"""CLI subcommands: each module defines NAME, HELP, add_arguments(parser) and run(args) -> int."""

from __future__ import annotations

import argparse
from pathlib import Path


def path_arg(text: str) -> Path:
    """argparse ``type`` for a path argument: an empty string is refused (``Path("")`` is the
    current folder: ``bake -o ""`` baked every output into it and exited 0)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"an empty path ({text!r}): name a file or folder")
    return Path(text)
