"""Staged output folders: files are written to a temporary folder, then moved into place.

A failed run therefore leaves no output folder (and no partial files) behind.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from alphatheta.errors import input_error

__all__ = ["staged_output_dir"]


@contextmanager
def staged_output_dir(out_dir: str | Path) -> Iterator[Path]:
    """Yield a temporary folder beside ``out_dir``; on success move its files into place.

    Parameters
    ----------
    out_dir : str or Path
        Final folder. Created (with parents) if missing; if it exists, files of the same
        name are replaced and other files are left alone.

    Yields
    ------
    Path
        The temporary folder to write into.

    Raises
    ------
    InputError
        If ``out_dir`` exists and is not a folder.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise input_error(f"cannot write to {out_dir}", expected="a folder path",
                          found="an existing file", fix="choose another --out")
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.partial-", dir=out_dir.parent))
    try:
        yield staging
        if out_dir.exists():
            for item in staging.iterdir():
                os.replace(item, out_dir / item.name)
            staging.rmdir()
        else:
            os.replace(staging, out_dir)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
