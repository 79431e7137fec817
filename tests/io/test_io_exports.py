"""The public API of armrecruit.io and armrecruit.kinematics: honest __all__, lazy imports."""

from __future__ import annotations

import subprocess
import sys
import types

import pytest

import armrecruit
import armrecruit.io
import armrecruit.kinematics


@pytest.mark.parametrize("package", [armrecruit.io, armrecruit.kinematics])
def test_all_is_exactly_the_public_names(package) -> None:
    public = {
        name
        for name, value in vars(package).items()
        if not name.startswith("_") and not isinstance(value, types.ModuleType)
    } - {"annotations"}
    assert set(package.__all__) == public
    for name in package.__all__:
        assert getattr(package, name).__module__.startswith(package.__name__)


def test_top_level_lazy_names_resolve() -> None:
    assert armrecruit.read_trajectory is armrecruit.io.read_trajectory
    assert armrecruit.Trajectory is armrecruit.io.Trajectory
    assert armrecruit.compute_kinematics is armrecruit.kinematics.compute_kinematics
    assert armrecruit.Kinematics is armrecruit.kinematics.Kinematics


def test_importing_does_not_load_opensim_or_matplotlib() -> None:
    code = (
        "import sys, armrecruit.io, armrecruit.kinematics\n"
        "heavy = sorted(m for m in ('opensim', 'matplotlib') if m in sys.modules)\n"
        "print(','.join(heavy))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert result.stdout.strip() == ""
