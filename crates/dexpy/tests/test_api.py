"""The public API is documented and its type stubs are complete."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

import dexcore
from dexcore import _dexcore

STUBS = Path(_dexcore.__file__).with_name("_dexcore.pyi")


def public(obj: object) -> list[str]:
    return [n for n in dir(obj) if not n.startswith("_")]


def test_every_public_name_has_a_docstring() -> None:
    assert (dexcore.__doc__ or "").strip()
    for name in dexcore.__all__:
        if name == "__version__":
            continue
        item = getattr(dexcore, name)
        assert (item.__doc__ or "").strip(), name
        if inspect.isclass(item) and not issubclass(item, BaseException):
            for member in public(item):
                assert (getattr(item, member).__doc__ or "").strip(), f"{name}.{member}"


def test_viz_is_documented() -> None:
    viz = pytest.importorskip("dexcore.viz")
    assert (viz.__doc__ or "").strip()
    for name in viz.__all__:
        assert (getattr(viz, name).__doc__ or "").strip(), name


def test_stubs_declare_every_native_name_and_member() -> None:
    assert STUBS.is_file() and STUBS.with_name("py.typed").is_file()
    tree = ast.parse(STUBS.read_text())
    declared: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            declared[node.name] = {n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AnnAssign)) and hasattr(n, "name")} | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)}
        elif isinstance(node, ast.FunctionDef):
            declared[node.name] = set()
    for name in public(_dexcore):
        item = getattr(_dexcore, name)
        assert name in declared, f"{name} is missing from _dexcore.pyi"
        if inspect.isclass(item) and not issubclass(item, BaseException):
            missing = set(public(item)) - declared[name]
            assert not missing, f"{name}: {sorted(missing)} missing from _dexcore.pyi"
    extra = set(declared) - set(public(_dexcore))
    assert not extra, f"_dexcore.pyi declares {sorted(extra)}, which the module lacks"


def test_stubs_match_the_module_and_the_package_type_checks(tmp_path: Path) -> None:
    """mypy's stubtest against the built module, and mypy over the package and the examples."""
    pytest.importorskip("mypy")
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[3]
    stubtest = subprocess.run([sys.executable, "-m", "mypy.stubtest", "dexcore._dexcore", "--ignore-disjoint-bases"],
                              capture_output=True, text=True, cwd=tmp_path)
    assert stubtest.returncode == 0, stubtest.stdout + stubtest.stderr
    package = root / "crates" / "dexpy" / "python" / "dexcore"
    checked = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "cache"), str(package),
                              str(root / "examples"), str(root / "crates" / "dexpy" / "benches")],
                             capture_output=True, text=True, cwd=tmp_path)
    assert checked.returncode == 0, checked.stdout + checked.stderr
