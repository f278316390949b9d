"""The ``lsd`` command-line tool: one module per subcommand (``add_arguments`` and ``run``).

Every subcommand prints the message of a library error (:class:`planners.errors.LsdError`)
and exits with status 2, without a traceback; a library error that names a
parameter is shown with the flag that sets it. SIGINT or SIGTERM stops a long job
cleanly: it says what was kept and how to resume, and exits with 128 + the
signal's number (130 for Ctrl-C, 143 for SIGTERM).

Example:
    >>> from lsd.cli import main
    >>> main(["envs"]) == 0  # doctest: +ELLIPSIS
    lsd/Geometric2D-v0 ...
    True
"""

from __future__ import annotations

import argparse
import importlib
import sys

from lsd import __version__
from lsd.jobs import JobInterrupted
from planners.errors import InvalidInput, LsdError, format_value

#: subcommand -> (module, help)
COMMANDS = {
    "envs": ("lsd.cli.envs", "list the registered environment ids"),
    "problem": ("lsd.cli.problem", "write the problem that reset(seed=S) draws as JSON"),
    "plan": ("lsd.cli.plan", "solve a problem file with a planner"),
    "generate": ("lsd.cli.generate", "make a demonstration dataset (near-optimal solutions, states along them)"),
    "train": ("lsd.cli.train", "train a CVAE sampler on a demonstration dataset"),
    "demo": ("lsd.cli.demo", "the main demo: shipped learned samplers vs uniform, table and plots"),
    "evaluate": ("lsd.cli.evaluate", "compare samplers on the same seeded problems (results.csv + plots)"),
    "reference": ("lsd.cli.reference", "reference costs of seeded problems (exact optimum or best of long runs)"),
    "select": ("lsd.cli.select_recipe", "choose β and the latent size by validation planning (within 5% at N = 200)"),
    "experiment": ("lsd.cli.experiment", "run one of the paper's experiments: results, figures, claims table"),
    "rl": ("lsd.cli.rl", "the RL baseline: lsd rl train (stable-baselines3, safetensors policies)"),
}


def _flags(parser: argparse.ArgumentParser, aliases: dict[str, str]) -> dict[str, str]:
    """Library parameter name -> the flag that sets it: argparse's dests, then the module's ``FLAGS``."""
    flags = {a.dest: a.option_strings[-1] for a in parser._actions if a.option_strings and a.dest != "help"}
    flags.update(aliases)
    return flags


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lsd", description="Learned sampling distributions for motion planning.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_text) in COMMANDS.items():
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip().splitlines()[0])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _flags=_flags(p, getattr(mod, "FLAGS", {})))
    return parser


def error_message(err: LsdError, flags: dict[str, str]) -> str:
    """The error's message, with the parameter it names shown as its command-line flag."""
    if isinstance(err, InvalidInput) and err.field in flags:
        return f"{flags[err.field]}: expected {err.expected}, got {format_value(err.got)}"
    return str(err)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``lsd`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except LsdError as err:
        print(f"lsd {args.command}: error: {error_message(err, args._flags)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `lsd plan ... --json | head`
        return 0
    except OSError as err:  # a full disk, a folder made read-only while the job ran, ...
        where = f"{err.filename}: " if err.filename else ""
        print(f"lsd {args.command}: error: {where}{err.strerror or err} (finished parts are kept; "
              "fix it and run the same command again)", file=sys.stderr)
        return 2
    except JobInterrupted as stop:
        print(f"lsd {args.command}: {stop.message}", file=sys.stderr)
        return stop.exit_status
    except KeyboardInterrupt:
        print(f"lsd {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
