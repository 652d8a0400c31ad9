"""The ``uavplan`` command line: ``plan``, ``bench``, ``render`` and friends.

Each subcommand lives in its own module that exposes ``add_arguments(parser)``
and ``run(args) -> int``. Commands of other packages (the service's ``serve``,
the worker's ``worker``, the client's ``submit``) register themselves through
the ``uavplan.commands`` entry-point group, so this pure library never imports
them. Only the module of the command being run is imported (``uavplan plan`` does
not pay for matplotlib, scipy.stats, httpx or redis); the listing of
``uavplan --help`` imports them all for their descriptions.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib
import os
import sys
from collections.abc import Sequence

from planner_core import __version__
from planner_core.errors import PlannerError

#: Built-in subcommands: name -> (module, one-line help).
BUILTIN_COMMANDS: dict[str, tuple[str, str]] = {
    "bench": (
        "planner_core.cli.bench",
        "run the optimizers on the benchmark functions (Table 6)",
    ),
    "compile": (
        "planner_core.cli.compile",
        "compile the planner's kernels ahead of time (a fast start for every process)",
    ),
    "paper": (
        "planner_core.cli.paper",
        "reproduce the paper's Table 8 under each constraint handling and start",
    ),
    "plan": ("planner_core.cli.plan", "plan a mission file to GeoJSON"),
    "render": ("planner_core.cli.render", "draw a coordinated plan (GeoJSON) as an image"),
    "replan": ("planner_core.cli.replan", "replan a running mission from its plan (GeoJSON)"),
    "quality": (
        "planner_core.cli.quality",
        "measure the optimizers' routes against the reference planner's lower bound",
    ),
}


def _plugin_commands() -> dict[str, tuple[str, str]]:
    from importlib.metadata import entry_points  # 0.1 s: not for a built-in command

    found: dict[str, tuple[str, str]] = {}
    for ep in entry_points(group="uavplan.commands"):
        found[ep.name] = (ep.value, f"(from {ep.value})")
    return found


def _command_in(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word not starting with '-'), if any."""
    return next((a for a in argv if not a.startswith("-")), None)


def build_parser(
    command: str | None = None,
) -> tuple[argparse.ArgumentParser, dict[str, str]]:
    """The parser, and the module of each subcommand whose options it holds.

    With ``command`` only that subcommand's module is imported (the others are
    listed by their one-line help); with None every module is.
    """
    parser = argparse.ArgumentParser(
        prog="uavplan", description="Coordinated multi-UAV route planning with OLTC-MFO."
    )
    parser.add_argument("--version", action="version", version=f"uavplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules: dict[str, str] = {}
    builtin_only = command in BUILTIN_COMMANDS
    commands = BUILTIN_COMMANDS if builtin_only else {**_plugin_commands(), **BUILTIN_COMMANDS}
    for name, (module_name, help_text) in sorted(commands.items()):
        if command is not None and name != command:
            sub.add_parser(name, help=help_text)
            continue
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            if name in BUILTIN_COMMANDS:  # the library's own command: a broken import fails
                raise
            # a plugin command whose optional extra is not installed
            sub.add_parser(name, help=f"{help_text} [unavailable: {exc}]")
            continue
        doc = (module.__doc__ or help_text).strip().splitlines()[0]
        p = sub.add_parser(name, help=doc, description=module.__doc__)
        module.add_arguments(p)
        modules[name] = module_name
    return parser, modules


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command in ``argv`` (None: this process's arguments); its exit code."""
    own_process = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    collecting = gc.isenabled()
    gc.disable()  # importing allocates much and frees little: no collections meanwhile
    try:
        parser, modules = build_parser(_command_in(argv))
    finally:
        if collecting:
            gc.enable()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.command not in modules:
        print(f"uavplan {args.command}: this command's extra is not installed", file=sys.stderr)
        return 2
    module = importlib.import_module(modules[args.command])
    if own_process:  # a process that runs this one command (not a caller's main(argv))
        # What is imported lives until the exit: out of the collector's sight, so that
        # neither the collections while the command runs nor the ones at exit walk
        # numba's and the libraries' objects again (0.6 s of CPU at the exit of a plan).
        gc.collect()
        gc.freeze()
    try:
        code = int(module.run(args))
    except PlannerError as exc:
        print(f"uavplan {args.command}: error: {exc}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print(f"uavplan {args.command}: interrupted", file=sys.stderr)
        return 130
    if own_process and getattr(module, "EXIT_AT_ONCE", False):
        _exit_at_once(code)
    return code


def _exit_at_once(code: int) -> None:
    """End this process now, without tearing the interpreter down.

    For a command that declares ``EXIT_AT_ONCE`` (its files written and closed, no
    thread, process or handler left that needs the interpreter's exit): freeing
    every module's objects one by one takes about 0.15 s after a plan, a tenth of
    the process (issue 21). The standard streams are flushed first.
    """
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe: nothing more to say
            stream.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
