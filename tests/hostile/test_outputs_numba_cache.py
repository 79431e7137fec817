"""C6: no writable numba cache location must not crash the tool (issue 14).

The package is copied into a temporary folder where nothing can be cached: every
``__pycache__`` is a regular file (so no folder of that name can be made, not even by root)
and the folders are read-only; ``HOME``, ``XDG_CACHE_HOME`` and ``NUMBA_CACHE_DIR`` point
below a regular file. numba's ``cache=True`` then finds no locator; armrecruit must compile
without the cache and say so in one warning.

numba refuses at decoration time, so importing every kernel module proves each of them
falls back (three once took numba's ``njit`` directly and crashed ``moments --kinematics
causal``, ``stream`` and ``uncertainty``); one command then compiles kernels uncached and
writes its files. ``moments`` compiles the inverse dynamics and the file writer; ``analyze``
would compile the solver as well, the same fallback at twice the cost.
"""

from __future__ import annotations

import ast
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import armrecruit

PACKAGE = Path(armrecruit.__file__).resolve().parent


def _read_only_copy(root: Path) -> Path:
    target = root / "site" / "armrecruit"
    shutil.copytree(PACKAGE, target, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    folders = [Path(d) for d, _, _ in os.walk(target)]
    for folder in folders:
        (folder / "__pycache__").write_text("not a folder\n")
    for folder in folders:
        folder.chmod(stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP)
    return target.parent


def _make_writable(root: Path) -> None:
    for folder, _, _ in os.walk(root):
        Path(folder).chmod(0o755)


def _kernel_modules() -> list[str]:
    """Every module of the package that imports numba or the cache fallback (its kernels)."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "_numba_cache.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        if imported & {"numba", "armrecruit._numba_cache"}:
            parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
            names.append(".".join(parts))
    return names


def _numba_decorators(tree: ast.AST) -> list[str]:
    """numba decorators a module takes from numba itself (``from numba import njit``,
    ``numba.njit``): they would raise instead of falling back."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "numba":
            found += [a.name for a in node.names if a.name in _DECORATORS]
        elif (
            isinstance(node, ast.Attribute)
            and node.attr in _DECORATORS
            and isinstance(node.value, ast.Name)
            and node.value.id == "numba"
        ):
            found.append(f"numba.{node.attr}")
    return found


_DECORATORS = {"njit", "jit", "vectorize", "guvectorize", "cfunc", "stencil"}


def _hostile_env(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    site = _read_only_copy(tmp_path)
    not_a_folder = tmp_path / "home-is-a-file"
    not_a_folder.write_text("")
    env = {
        **os.environ,
        "PYTHONPATH": str(site),
        "HOME": str(not_a_folder),
        "XDG_CACHE_HOME": str(not_a_folder / "cache"),
        "NUMBA_CACHE_DIR": str(not_a_folder / "numba"),
    }
    env.pop("ARMRECRUIT_DEBUG", None)
    return site, env


def test_every_kernel_takes_its_decorator_from_the_cache_fallback() -> None:
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "_numba_cache.py":
            continue
        found = _numba_decorators(ast.parse(path.read_text(encoding="utf-8")))
        if found:
            offenders[str(path.relative_to(PACKAGE))] = found
    assert offenders == {}, "use armrecruit._numba_cache's njit/vectorize instead"
    assert len(_kernel_modules()) >= 9


def test_the_detector_sees_numba_decorators() -> None:
    tree = ast.parse("from numba import njit, prange\nimport numba\nf = numba.vectorize(g)\n")
    assert _numba_decorators(tree) == ["njit", "numba.vectorize"]


def test_every_kernel_module_imports_with_one_warning(tmp_path: Path) -> None:
    site, env = _hostile_env(tmp_path)
    modules = _kernel_modules()
    code = (
        "import warnings, importlib\n"
        "from armrecruit._numba_cache import NumbaCacheWarning\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        f"    for name in {modules!r}:\n"
        "        importlib.import_module(name)\n"
        "print(sum(issubclass(w.category, NumbaCacheWarning) for w in caught), len(caught))\n"
    )
    try:
        run = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
            timeout=300,
        )  # fmt: skip
        assert run.returncode == 0, run.stderr
        assert run.stdout.split() == ["1", "1"], run.stdout + run.stderr
    finally:
        _make_writable(site)


def test_read_only_install_without_writable_home_runs_with_one_warning(tmp_path: Path) -> None:
    site, env = _hostile_env(tmp_path)
    out = tmp_path / "out"
    try:
        run = subprocess.run(
            [
                sys.executable,
                "-m",
                "armrecruit.cli",
                "moments",
                "--load-kg",
                "2",
                "--out",
                str(out),
            ],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
            timeout=600,
        )
        assert run.returncode == 0, run.stderr
        lines = run.stderr.splitlines()
        cache_lines = [line for line in lines if "numba found no writable cache folder" in line]
        assert len(cache_lines) == 1, run.stderr
        assert cache_lines[0].startswith("armrecruit: warning: ")
        assert "Traceback" not in run.stderr
        assert (out / "load_2kg" / "joint_moments.sto").is_file()
        cached = [p for p in site.rglob("*") if p.suffix in (".nbi", ".nbc")]
        assert cached == []
    finally:
        _make_writable(site)
