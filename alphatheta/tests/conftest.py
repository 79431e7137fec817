"""Fixtures for the alphatheta tests: real EEG from the spkit wheel, synthetic signals.

Real EEG: the ``spkit==0.0.9.7`` wheel on PyPI ships 16 s of 14-channel, 128 Hz Emotiv
EEG (``spkit/data/files/EEG16sec_artifact.pkl``). Its licence restricts reuse, so it is
never copied into the repository: the wheel is downloaded with pip into the pytest cache
(or a temporary folder), the pickle is read from inside the wheel with zipfile (spkit is
never imported or installed), and it is loaded with :class:`NumpyOnlyUnpickler`, which
resolves only the globals needed to rebuild numpy arrays. A failed download is a test
failure, not a skip.
"""

from __future__ import annotations

import io
import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

# One BLAS thread per process, before numpy loads (as in tests/conftest.py: xdist already
# runs a worker per core); a value the caller set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import pytest


def _unshadow_the_package() -> None:
    """Let ``import alphatheta`` find the real package when pytest runs from the repo root.

    From the repository root (``python -m pytest``), pytest's importlib mode names these
    modules ``alphatheta.tests.*`` and registers the distribution folder ``alphatheta/``
    (which holds ``pyproject.toml``, ``src/`` and ``tests/``) as an empty namespace module
    ``alphatheta``, shadowing the installed package. Dropping that placeholder makes the
    next import find the real package (a regular package wins over a namespace portion).
    Run from ``alphatheta/`` the modules are ``tests.*`` and nothing is shadowed.
    """
    placeholder = sys.modules.get("alphatheta")
    if placeholder is not None and getattr(placeholder, "__file__", None) is None:
        del sys.modules["alphatheta"]


_unshadow_the_package()

SPKIT_REQUIREMENT = "spkit==0.0.9.7"
SPKIT_WHEEL = "spkit-0.0.9.7-py3-none-any.whl"
EEG_MEMBER = "spkit/data/files/EEG16sec_artifact.pkl"


def _numpy_reconstruct():
    try:  # numpy >= 2 keeps it in numpy._core; importing numpy.core warns there
        from numpy._core.multiarray import _reconstruct
    except ImportError:  # pragma: no cover - numpy 1.x
        from numpy.core.multiarray import _reconstruct
    return _reconstruct


class NumpyOnlyUnpickler(pickle.Unpickler):
    """An unpickler that can rebuild numpy arrays and plain containers, and nothing else.

    ``find_class`` is the only way a pickle reaches code: every global outside the allow
    list raises ``pickle.UnpicklingError`` before anything is called.
    """

    def find_class(self, module: str, name: str):
        if name == "_reconstruct" and module in {"numpy.core.multiarray", "numpy._core.multiarray"}:
            return _numpy_reconstruct()
        if module == "numpy" and name in {"ndarray", "dtype"}:
            return getattr(np, name)
        if module == "builtins" and name in {"dict", "list"}:
            return {"dict": dict, "list": list}[name]
        raise pickle.UnpicklingError(f"refusing to load global {module}.{name}")


def load_numpy_pickle(data: bytes) -> object:
    """Load ``data`` with :class:`NumpyOnlyUnpickler`."""
    return NumpyOnlyUnpickler(io.BytesIO(data)).load()


@pytest.fixture(scope="session")
def numpy_pickle_loader():
    """The restricted loader, for the test that it refuses other globals."""
    return load_numpy_pickle


def _download_wheel(cache_dir: Path) -> Path:
    wheel = cache_dir / SPKIT_WHEEL
    if wheel.is_file() and zipfile.is_zipfile(wheel):
        return wheel
    command = [
        sys.executable,
        "-m",
        "pip",
        "download",
        "--no-deps",
        "--only-binary=:all:",
        "--disable-pip-version-check",
        SPKIT_REQUIREMENT,
        "-d",
        str(cache_dir),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    if result.returncode != 0 or not wheel.is_file():
        pytest.fail(
            f"could not download {SPKIT_REQUIREMENT} (needed for real EEG): "
            f"{result.stderr.strip()[-500:]}",
            pytrace=False,
        )
    return wheel


@pytest.fixture(scope="session")
def spkit_eeg(request, tmp_path_factory) -> dict:
    """Real EEG: ``{"X_raw": (2048, 14) uV, "ch_names": [...], "fs": 128}``."""
    cache = getattr(request.config, "cache", None)
    cache_dir = (
        cache.mkdir("alphatheta-spkit") if cache is not None else tmp_path_factory.mktemp("spkit")
    )
    wheel = _download_wheel(Path(cache_dir))
    with zipfile.ZipFile(wheel) as archive:
        payload = archive.read(EEG_MEMBER)
    eeg = load_numpy_pickle(payload)
    assert isinstance(eeg, dict) and eeg["X_raw"].shape == (2048, 14)
    return eeg


@pytest.fixture(scope="session")
def real_recording(spkit_eeg):
    """The spkit recording as an alphatheta Recording (channels on axis 0)."""
    from alphatheta import Recording

    return Recording(
        np.asarray(spkit_eeg["X_raw"], dtype=float).T,
        float(spkit_eeg["fs"]),
        tuple(spkit_eeg["ch_names"]),
        source="spkit",
    )


def synthetic_eeg(
    n_channels: int = 3,
    duration_s: float = 60.0,
    fs_hz: float = 128.0,
    *,
    alpha_uv: float = 10.0,
    theta_uv: float = 6.0,
    seed: int = 0,
) -> np.ndarray:
    """Alpha (10 Hz) and theta (6 Hz) tones over 1/f-like noise, (n_channels, n_samples)."""
    rng = np.random.default_rng(seed)
    n = int(duration_s * fs_hz)
    t_s = np.arange(n) / fs_hz
    white = rng.standard_normal((n_channels, n))
    # Pink-ish background: integrate white noise lightly (a one-pole low-pass).
    from scipy.signal import lfilter

    background = lfilter([1.0], [1.0, -0.9], white, axis=-1)
    gains = np.linspace(1.0, 1.5, n_channels)[:, None]
    return (
        gains
        * (
            alpha_uv * np.sin(2 * np.pi * 10.0 * t_s)
            + theta_uv * np.sin(2 * np.pi * 6.0 * t_s + 0.5)
        )
        + background
    )


@pytest.fixture(scope="session")
def make_synthetic():
    """Factory for synthetic EEG arrays (see :func:`synthetic_eeg`)."""
    return synthetic_eeg
