"""Build the native modules (``cpp/motion_check.cpp``: the discrete checks with FCL;
``cpp/margin_sweep.cpp``: the certificate's sweep with coal) into build/native/.

It needs a C++17 compiler, Python's headers, Eigen and Debian's libfcl-dev (0.7: the
packages ``scripts/system_deps.sh`` installs for the C++ OMPL runner too), and the coal
wheel's own headers and library (the certificate's backend, linked as installed). The
files are named after a hash of the sources and the flags (``module_paths``), so a changed
source is never loaded stale: the loader (``geometry.collision.native``) looks for exactly
those files. ``python -m geometry.collision.native_build`` is ``make native``: it prints
the modules' paths, or one line saying what is missing and exits 0 (the planner then runs
its Python checks: same results, slower), or 2 with ``--require``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

NATIVE_DIR = Path(__file__).resolve().parent / "cpp"
#: module name -> its source; both include cpp/common.hpp
MODULES = {"_motion_check": "motion_check.cpp", "_margin_sweep": "margin_sweep.cpp"}
REPO_ROOT = Path(__file__).resolve().parents[2]
BUILD_DIR = REPO_ROOT / "build" / "native"
#: no fused multiply-adds and no fast-math: the poses must keep Python's bits
FLAGS = ("-O2", "-std=c++17", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
EIGEN_INCLUDE = Path("/usr/include/eigen3")
FCL_HEADER = Path("/usr/include/fcl/fcl.h")
BUILD_TIMEOUT_S = 600


class NativeUnavailable(RuntimeError):
    """The native module cannot be built here (a missing compiler, header or library)."""


def source_hash() -> str:
    """Twelve hex digits of the sha256 of the sources and the build flags."""
    h = hashlib.sha256()
    for src in sorted(NATIVE_DIR.iterdir()):
        if src.suffix in (".cpp", ".hpp"):
            h.update(src.name.encode() + b"\0" + src.read_bytes())
    h.update(" ".join(FLAGS).encode())
    h.update(sysconfig.get_config_var("EXT_SUFFIX").encode())
    return h.hexdigest()[:12]


def module_paths(build_dir: Path = BUILD_DIR) -> dict[str, Path]:
    """Where each module of ``MODULES`` for the current sources lives, by name (they may
    not exist yet; the sources are hashed once)."""
    tag = f"{source_hash()}{sysconfig.get_config_var('EXT_SUFFIX')}"
    return {name: Path(build_dir) / f"{name}_{tag}" for name in MODULES}


def _compiler() -> str:
    for name in (os.environ.get("CXX", ""), "g++", "c++"):
        if name and shutil.which(name):
            return name
    raise NativeUnavailable("native: no C++ compiler (apt-get install g++)")


def _coal_prefix() -> Path:
    """The prefix of the installed coal wheel (its headers and libcoal.so: cmeel's
    layout, ``<prefix>/lib/python3.X/site-packages/coal``)."""
    spec = importlib.util.find_spec("coal")
    if spec is None or spec.origin is None:
        raise NativeUnavailable("native: the coal package is not installed (pip install coal)")
    prefix = Path(spec.origin).resolve().parents[4]
    if not (prefix / "include" / "coal" / "collision.h").is_file():
        raise NativeUnavailable(f"native: coal's headers are not under {prefix / 'include'}")
    return prefix


def build_modules(build_dir: Path = BUILD_DIR, force: bool = False) -> dict[str, Path]:
    """Build the modules whose files are missing (or all with ``force``); return their
    paths by name.

    Raises NativeUnavailable with one line naming what is missing, or the compiler's
    first error line when a build fails.
    """
    out = module_paths(build_dir)
    for name, target in out.items():
        if force or not target.is_file():
            _compile(NATIVE_DIR / MODULES[name], target, fcl=name == "_motion_check")
    for old in Path(build_dir).glob("_*_*"):  # other sources' builds
        if old not in out.values() and not old.name.endswith(".tmp"):
            old.unlink(missing_ok=True)
    return out


def _compile(source: Path, target: Path, fcl: bool) -> None:
    """One module: FCL's (Debian libfcl) or coal's (the wheel's libcoal), never both in
    one module (their two octomap versions would share its symbol scope)."""
    cxx = _compiler()
    include = Path(sysconfig.get_paths()["include"])
    needs = [(include / "Python.h", "the Python headers (python3-dev)")]
    needs += [(EIGEN_INCLUDE, "libeigen3-dev"), (FCL_HEADER, "libfcl-dev")] if fcl else []
    for need, package in needs:
        if not need.exists():
            raise NativeUnavailable(f"native: missing {need} (apt-get install {package})")
    if fcl:
        libs = [f"-I{EIGEN_INCLUDE}", "-lfcl"]
    else:
        coal = _coal_prefix()
        libs = [f"-I{EIGEN_INCLUDE}", f"-I{coal / 'include'}", f"-L{coal / 'lib'}", "-lcoal"]
        libs.append(f"-Wl,-rpath,{coal / 'lib'}")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
    cmd = [cxx, *FLAGS, f"-I{include}", str(source), "-o", str(tmp), *libs]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        tmp.unlink(missing_ok=True)
        raise NativeUnavailable(f"native: the build took over {BUILD_TIMEOUT_S} s") from None
    if done.returncode != 0:
        tmp.unlink(missing_ok=True)
        lines = done.stderr.splitlines()
        first = next((ln for ln in lines if "error" in ln), lines[0] if lines else "")
        raise NativeUnavailable(f"native: building {source.name} failed: {first}")
    os.replace(tmp, target)


def main(argv: list[str] | None = None) -> int:
    """``make native``: build if needed; print the path or the one-line reason."""
    args = sys.argv[1:] if argv is None else argv
    try:
        for path in build_modules(force="--force" in args).values():
            print(path)
    except NativeUnavailable as exc:
        print(f"{exc}; the planner uses its Python checks (same results, slower)")
        return 2 if "--require" in args else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
