"""Building the native modules: hash-named files, one-line reasons when a tool is missing,
``make native``'s exit codes."""

from __future__ import annotations

import pytest

from geometry.collision import native_build


def test_module_paths_follow_the_sources(monkeypatch, tmp_path) -> None:
    names = {p.name for p in native_build.module_paths(tmp_path).values()}
    assert len(names) == 2 and all(native_build.source_hash() in n for n in names)
    monkeypatch.setattr(native_build, "FLAGS", (*native_build.FLAGS, "-DCHANGED"))
    assert native_build.module_paths(tmp_path)["_motion_check"].name not in names


def test_a_missing_compiler_is_one_line(monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setattr(native_build.shutil, "which", lambda name: None)
    with pytest.raises(native_build.NativeUnavailable, match="no C\\+\\+ compiler"):
        native_build.build_modules(tmp_path)
    build = native_build.build_modules
    monkeypatch.setattr(native_build, "build_modules", lambda force=False: build(tmp_path))
    assert native_build.main([]) == 0
    out = capsys.readouterr().out.strip()
    assert len(out.splitlines()) == 1 and "Python checks" in out
    assert native_build.main(["--require"]) == 2
    assert not list(tmp_path.iterdir())  # nothing half-built


def test_a_missing_header_names_its_package(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(native_build, "FCL_HEADER", tmp_path / "no" / "fcl.h")
    with pytest.raises(native_build.NativeUnavailable, match="libfcl-dev"):
        native_build.build_modules(tmp_path)
