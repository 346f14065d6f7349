"""What the ``python -m opspace.study`` and ``python -m opspace.viz`` commands share."""
from __future__ import annotations

import os
import sys
from collections.abc import Iterable


def report(lines: Iterable[str]) -> int:
    """Prints `lines` to standard output and returns the exit status: 0, or 141 quietly
    when the reader went away (``… | head``), as the command line does."""
    try:
        for line in lines:
            print(line)
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return 0
