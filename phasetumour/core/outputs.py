"""Where commands write: one check that an output directory can be made and written."""

import os
from pathlib import Path

from .errors import UserError


def output_directory(directory):
    """``directory``, created if need be, or a :class:`UserError` naming ``--out``."""
    out = Path(directory)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {directory}: cannot create directory ({exc.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"--out {directory}: directory is not writable")
    return out
