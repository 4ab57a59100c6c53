"""The ``robotol`` command line: a thin layer over ``core``.

Each sub-command lives in its own module with ``add_parser(subparsers)``,
which registers it and sets ``run``. ``robotol`` with no command (or with a
project path) opens the GUI; ``--headless`` or no display prints the check
report instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from robotol.app.cli.common import CommandError

#: Modules of the sub-commands, in the order ``--help`` lists them.
COMMANDS = (
    "samples", "check", "allocate", "autofix", "transfer", "delta_design",
    "export", "import_workbook", "report",
)
DEFAULT_PROJECT = "sample:robot-a"


def version() -> str:
    """The installed distribution's version (``robotol.core.__version__``)."""
    from robotol.core import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robotol",
        description="Allocate and prove robot tolerances (serial D-H robots and delta robots).",
    )
    parser.add_argument("--version", action="version", version=f"robotol {version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"robotol.app.cli.{name}").add_parser(subparsers)
    return parser


def _has_display() -> bool:
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if platform in ("offscreen", "minimal"):
        return False  # a window nobody can see would wait forever
    if sys.platform in ("win32", "darwin") or platform:
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _uses_xcb() -> bool:
    """Whether Qt will pick its X11 (xcb) platform plugin."""
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if not sys.platform.startswith("linux"):
        return False
    if platform:
        return platform.split(":")[0] == "xcb"
    return bool(os.environ.get("DISPLAY")) and not os.environ.get("WAYLAND_DISPLAY")


#: Environment variables that set the BLAS libraries' thread counts (OpenBLAS, MKL).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def open_gui_or_report(argv: list[str]) -> int:
    """``robotol [PROJECT] [--headless]``: the GUI, or the check report without a display."""
    parser = argparse.ArgumentParser(prog="robotol")
    parser.add_argument("project", nargs="?", default=None)
    parser.add_argument("--headless", action="store_true",
                        help="print the project's check report instead of opening the GUI")
    args = parser.parse_args(argv)
    if args.headless or not _has_display():
        # The quick report at the survey poses (it says so); ``robotol check P`` certifies the workspace.
        check_args = build_parser().parse_args(["check", args.project or DEFAULT_PROJECT,
                                                "--scope", "survey"])
        return int(check_args.run(check_args))
    from robotol.app.cli import system_libraries

    # Before numpy loads: one BLAS thread per caller. The window's worker, render and GUI threads
    # already share the cores, and OpenBLAS's own threads on top made robot A's live check
    # 5-10x slower on a busy 2-core machine (benchmarks/bench_gui_responsiveness.py).
    for variable in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    try:
        from robotol.app.gui.main_window import run_gui
    except ImportError as exc:
        hint = system_libraries.missing_report(str(exc))
        sys.stderr.write(f"robotol: the GUI is not available ({exc}); use --headless\n"
                         + (f"robotol: {hint}\n" if hint else ""))
        return 2
    if _uses_xcb():
        # Without these Qt aborts the process with "could not load the Qt platform plugin xcb".
        hint = system_libraries.missing_report(groups=("screen",))
        if hint:
            sys.stderr.write(f"robotol: the GUI cannot open a window on this X11 screen; use --headless\n"
                             f"robotol: {hint}\n")
            return 2
    return run_gui(args.project)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices if parser._subparsers else None
    commands = set(choices or ())
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help", "--version")):
        try:
            return open_gui_or_report(argv)
        except CommandError as exc:
            sys.stderr.write(f"robotol: {exc}\n")
            return 2
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    from robotol.core.errors import RoboTolError
    from robotol.core.io.atomic_file import install_signal_cleanup

    install_signal_cleanup()  # a SIGTERM mid-save leaves no temporary file behind
    try:
        return int(args.run(args))
    except (CommandError, RoboTolError) as exc:
        sys.stderr.write(f"robotol {args.command}: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("robotol: interrupted\n")
        return 130
    except BrokenPipeError:
        # The reader went away (``robotol check --json | head``): end quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
