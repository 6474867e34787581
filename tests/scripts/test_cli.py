"""scripts.cli: one-line usage errors, exit codes, signals, the output-folder check."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from geometry.errors import InputError
from scripts import cli


def _parser() -> cli.ArgumentParser:
    ap = cli.ArgumentParser(prog="python -m scripts.thing")
    ap.add_argument("--n", type=int, required=True)
    ap.add_argument("--mode", choices=["a", "b"], default="a")
    return ap


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "the following arguments are required: --n"),
        (["--n", "x"], "argument --n: invalid int value: 'x'"),
        (["--n", "1", "--mode", "c"], "argument --mode: invalid choice: 'c'"),
        (["--n", "1", "extra"], "unrecognized arguments: extra"),
        (["--n", "1", "--n\nx"], "unrecognized arguments: --n\\nx"),
    ],
)
def test_usage_errors_are_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"thing: error: {message}")
    assert err.endswith("(see python -m scripts.thing --help)\n")


def test_help_still_prints_the_usage(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["--help"])
    assert exc.value.code == 0 and "usage: python -m scripts.thing" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("prog", "name"),
    [("python -m scripts.plan", "plan"), ("verify.py", "verify"), ("/x/bench", "bench")],
)
def test_command_names(prog: str, name: str) -> None:
    assert cli.command_name(prog) == name


def _raising(exc: BaseException):  # noqa: ANN202
    def main(argv: list[str] | None) -> int:
        raise exc

    return main


@pytest.mark.parametrize(
    ("exc", "code", "line"),
    [
        (InputError("--x: bad value 'y'"), 2, "cmd: error: --x: bad value 'y'"),
        (KeyboardInterrupt(), 130, "cmd: interrupted"),
        (cli.Terminated(15), 143, "cmd: terminated"),
        (PermissionError(13, "Permission denied", "/o/plan.json"), 2, "cmd: error: /o/plan.json"),
    ],
)
def test_run_turns_what_escapes_into_one_line_and_a_code(
    capsys: pytest.CaptureFixture[str], exc: BaseException, code: int, line: str
) -> None:
    assert cli.run(_raising(exc), "cmd") == code
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(line), err


def test_an_internal_error_is_exit_70_with_its_traceback(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert cli.run(_raising(ZeroDivisionError("oops")), "cmd") == 70
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError" in err
    assert err.splitlines()[-1].startswith("cmd: internal error (ZeroDivisionError: oops)")


def test_run_passes_the_code_through_and_restores_the_handlers() -> None:
    before = signal.getsignal(signal.SIGTERM)
    assert cli.run(lambda argv: 3, "cmd", []) == 3
    assert signal.getsignal(signal.SIGTERM) is before


def test_sigterm_unwinds_so_clean_ups_run(capsys: pytest.CaptureFixture[str]) -> None:
    cleaned = []

    def main(argv: list[str] | None) -> int:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10**7):  # the handler runs between bytecodes
                pass
            return 0
        finally:
            cleaned.append(True)

    assert cli.run(main, "cmd") == 143 and cleaned == [True]
    assert capsys.readouterr().err == "cmd: terminated\n"


@pytest.mark.parametrize(
    ("sig", "raised"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, cli.Terminated)]
)
def test_deferred_signals_take_effect_after_the_block(
    sig: int, raised: type[BaseException]
) -> None:
    done = []
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(raised), cli.signals_deferred():
        os.kill(os.getpid(), sig)
        for _ in range(10**6):
            pass
        done.append(True)
    assert done == [True]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    with cli.signals_deferred():  # nothing pending: nothing raised
        pass


def test_output_folder_check(tmp_path: Path) -> None:
    assert cli.check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()  # nothing created
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"^--out: .*file is a file, not a folder$"):
        cli.check_output_dir(tmp_path / "file")
    with pytest.raises(InputError, match=r"^--dir: .*sub: .*file is a file, not a folder$"):
        cli.check_output_dir(tmp_path / "file" / "sub", "--dir")
    for empty in ("", " "):  # Path("") is the current folder: not what was meant
        with pytest.raises(InputError, match=f"^--out: must name a folder, got '{empty}'$"):
            cli.check_output_dir(empty)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_output_folder_is_refused(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(InputError, match="not writable"):
            cli.check_output_dir(locked / "out")
    finally:
        locked.chmod(0o700)
