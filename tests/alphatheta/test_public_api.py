"""The curated public API and the no-work-at-import rule."""

from __future__ import annotations

import subprocess
import sys
import types

import alphatheta


def test_all_is_honest():
    # Submodules become attributes once imported (by other tests too): leave them out.
    public = {name for name, value in vars(alphatheta).items()
              if not name.startswith("_") and not isinstance(value, types.ModuleType)}
    assert set(alphatheta.__all__) == public | {"__version__"}
    for name in alphatheta.__all__:
        assert hasattr(alphatheta, name), name


def test_errors_inherit_builtins():
    assert issubclass(alphatheta.InputError, ValueError)
    assert issubclass(alphatheta.InputError, alphatheta.AlphaThetaError)


def test_import_loads_no_plotting_or_reader_library():
    code = ("import sys, alphatheta, alphatheta.cli, alphatheta.report; "
            "bad = [m for m in ('matplotlib', 'mne', 'edfio') if m in sys.modules]; "
            "print(','.join(bad))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True)
    assert result.stdout.strip() == ""
