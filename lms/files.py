"""Writing output files so that a failure never leaves a partial file behind."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path, write):
    """Call ``write(tmp_path)`` on a temporary file beside `path`, then move it into place.

    Parameters
    ----------
    path : str or Path
        The file to produce; its folder is created if needed.
    write : callable
        Writes the whole content to the path it is given.

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
