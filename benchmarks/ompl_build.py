"""Build the C++ OMPL runner (``benchmarks/ompl_cpp``) with CMake into build/ompl_cpp/.

The runner needs Debian's libompl-dev (1.5.2), libfcl-dev (0.7) and libassimp-dev, cmake
and a C++17 compiler. ``build_runner`` rebuilds when a source is newer than the binary
and raises ``RunnerUnavailable`` with one line naming what is missing otherwise.
``python -m benchmarks.ompl_build`` is ``make ompl-cpp``: the binary's path on success,
the one-line message and exit code 2 when something is missing.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

SOURCE_DIR = Path(__file__).resolve().parent / "ompl_cpp"
REPO_ROOT = SOURCE_DIR.parents[1]
BUILD_DIR = REPO_ROOT / "build" / "ompl_cpp"
BINARY_NAME = "ompl_runner"
#: CMake package name -> Debian package providing it
DEBIAN_PACKAGES = {"ompl": "libompl-dev", "fcl": "libfcl-dev", "assimp": "libassimp-dev"}
BUILD_TIMEOUT_S = 900


class RunnerUnavailable(RuntimeError):
    """The C++ runner cannot be built here (missing tools or Debian packages)."""


def runner_path(build_dir: Path = BUILD_DIR) -> Path:
    """Where the built runner lives (it may not exist yet)."""
    return Path(build_dir) / BINARY_NAME


def _sources() -> list[Path]:
    return sorted(p for p in SOURCE_DIR.iterdir() if p.suffix in (".cpp", ".hpp", ".txt"))


def is_stale(build_dir: Path = BUILD_DIR) -> bool:
    """True when the runner is missing or older than one of its sources."""
    binary = runner_path(build_dir)
    if not binary.is_file():
        return True
    built = binary.stat().st_mtime
    return any(src.stat().st_mtime > built for src in _sources())


def _missing_packages(cmake_output: str) -> list[str]:
    """Debian packages named by CMake's 'Could not find a package configuration' errors."""
    names = re.findall(r'provided by\s+"(\w+)"', cmake_output)
    return sorted({DEBIAN_PACKAGES.get(n.lower(), n) for n in names})


def build_runner(build_dir: Path = BUILD_DIR, force: bool = False) -> Path:
    """Build the runner if needed (or always with ``force``) and return its path.

    Raises RunnerUnavailable with a one-line message when cmake or a compiler is missing,
    when the Debian packages are not installed, or when the build fails.
    """
    build_dir = Path(build_dir)
    if not force and not is_stale(build_dir):
        return runner_path(build_dir)
    if shutil.which("cmake") is None:
        raise RunnerUnavailable("ompl-cpp: cmake is not installed (apt-get install cmake)")
    if shutil.which(os.environ.get("CXX", "c++")) is None and shutil.which("g++") is None:
        raise RunnerUnavailable("ompl-cpp: no C++ compiler (apt-get install g++)")
    build_dir.mkdir(parents=True, exist_ok=True)
    configure = subprocess.run(
        ["cmake", "-S", str(SOURCE_DIR), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release"],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
    )
    if configure.returncode != 0:
        missing = _missing_packages(configure.stdout + configure.stderr)
        if missing:
            raise RunnerUnavailable(
                f"ompl-cpp: missing Debian packages: {' '.join(missing)} "
                "(apt-get install them, or run bash scripts/system_deps.sh as root)"
            )
        raise RunnerUnavailable(f"ompl-cpp: cmake configure failed: {_last_error(configure)}")
    build = subprocess.run(
        ["cmake", "--build", str(build_dir), "-j", "2"],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT_S,
    )
    if build.returncode != 0:
        raise RunnerUnavailable(f"ompl-cpp: build failed: {_last_error(build)}")
    runner_path(build_dir).touch()  # newer than every source even if make skipped linking
    return runner_path(build_dir)


def _last_error(proc: subprocess.CompletedProcess[str]) -> str:
    lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()]
    return (errors or lines or ["no output"])[0][:300]


def main(argv: list[str] | None = None) -> int:
    """``make ompl-cpp``: build (if stale) and print the runner's path."""
    force = "--force" in (argv if argv is not None else sys.argv[1:])
    try:
        print(build_runner(force=force))
    except RunnerUnavailable as exc:
        print(exc, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
