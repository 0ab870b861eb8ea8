"""The `auvdock` command line: headless scenario runner.

    auvdock plan SCENARIO [--method idvd|idvd-rate|lglps7|lglps10|baseline] [--nodes N] [--cold] [--out traj.json]
    auvdock compare SCENARIO [--nodes 15,25,50,75] [--methods ...] [--repeat K] [--out compare.json]
    auvdock run SCENARIO [--method ...] [--seed S] [--rrd PATH | --no-record] [--json PATH]
    auvdock montecarlo SCENARIO [--set start|dock|both|seeds|...] [--trials N] [--hydro F] [--seed S]
                       [--workers N] [--scheduler ADDR] [--out DIR] [--resume] [--record]
                       [--method M] [--sweep KEY=START:STOP:COUNT [--sweep KEY2=...]]
    auvdock benchmark [--planners idvd,baseline,...] [--suite quick|full] [--seeds K] [--conditions ...]
                      [--workers N | --scheduler ADDR] [--out DIR] [--resume]
    auvdock reproduce [--out DIR] [--quick] [--workers N] [--seed S] [--figure N]
    auvdock replay PATH
    auvdock SUBCOMMAND ... --debug      (anywhere on the line: tracebacks on)

The rule, in one place (`main`), for every subcommand (one added later included):
- exit 0: success (a feasible plan; docked);
- exit 1: a valid request that did not succeed (an infeasible plan, a run that did not
  dock, an output that failed after the work): one line on stderr saying what happened;
- exit 2: bad input, refused before any work: one line naming the file or the option,
  the key and why; nothing written;
- exit 130: Ctrl-C, one line, whenever it comes (the heavy imports happen inside `main`);
  SIGTERM 143 and SIGHUP 129 the same way (auvdock/terminal.py);
- exit 141: stdout closed early (a pipe's reader left); the work ran to its end, every
  result file is written before anything is printed (a full stdout: exit 1);
- anything unexpected: one line "auvdock: internal error: ..." and exit 1.
No traceback reaches the terminal unless `--debug` asks for it. A subcommand returns 0,
or raises: `InputError` for exit 2, any other `AuvdockError` (or an `OSError` of a write)
for exit 1. Python's and MuJoCo's warnings never reach the terminal: `run` keeps them in
its result, `--debug` shows the others. docs/cli.md lists the limits and the cases.

Here: `main` and the rule. The options of every subcommand are in auvdock/cli_options.py,
the subcommands in auvdock/plan_commands.py (plan, compare), auvdock/run_command.py (run),
auvdock/replay_command.py (replay), auvdock/montecarlo.py, auvdock/benchmark/command.py and
auvdock/reproduce/. This module and the parser import only the standard library and
auvdock.errors at load time: numpy, the planners, MuJoCo and Rerun are imported by the
subcommand that needs them, when it runs.
"""

from __future__ import annotations

import os
import signal
import sys
import traceback
import warnings

from .cli_options import build_parser
from .errors import AuvdockError, InputError, OptionError
from .terminal import Guarded, Signals, one_line, say, standard_streams

__all__ = ["build_parser", "main"]


# ---------------------------------------------------------------- the rule
FLYING = frozenset({"run", "montecarlo", "benchmark", "reproduce"})  # the subcommands that fly the compiled simulator


def _check_environment(command: str) -> None:
    """Refuse (exit 2, one line) an environment the command cannot run in, before any work:
    NUMBA_DISABLE_JIT set to a non-zero integer, as numba reads it (anything else numba
    ignores with a warning), for a command that flies. The control tick and the passive force
    read their arrays through numba intrinsics (sim/jit.py), which have no pure-Python form:
    every run ended in an internal NotImplementedError. plan and compare run without it."""
    value = os.environ.get("NUMBA_DISABLE_JIT", "0")
    try:
        disabled = int(value) != 0
    except ValueError:
        disabled = False
    if command in FLYING and disabled:
        why = "the simulator's control tick and passive force are compiled code with no pure-Python form: unset it (plan and compare run without the JIT)"
        raise OptionError(f"NUMBA_DISABLE_JIT={value}", why)


def _failed(code: int, message: str, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    say(message)
    return code


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand under the rule of the module docstring; returns the exit status."""
    as_program = argv is None
    Signals.seen = None
    handled = Signals.install() if as_program else []
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    if as_program:
        standard_streams()
        if not debug:  # "Exception ignored in ..." (a finaliser a signal cut short) stays off the terminal
            sys.unraisablehook = lambda unraisable: None
    if not debug:
        os.environ.setdefault("RUST_LOG", "off")  # Rerun's own log lines (a viewer that went away) stay off the terminal
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, _ = Guarded(sys.stdout, 1), Guarded(sys.stderr, 2)
    try:
        status = _run(argv, debug)
        out.flush()
        return _output_fault(out.fault, status)
    finally:
        sys.stdout, sys.stderr = streams
        for sig in handled:
            # the result is out: a signal while the interpreter shuts down (Rerun's and
            # MuJoCo's clean-up) ends the process (status 128 + N), not in a traceback
            signal.signal(sig, signal.SIG_DFL)


def _output_fault(fault: BaseException | None, status: int) -> int:
    """A run that succeeded but could not print all of its output: 141 for a reader that
    left (a closed pipe, as a shell reports SIGPIPE), 1 for another fault (a full device);
    one line. The work ran to its end and every file it writes is written."""
    if fault is None or status != 0:
        return status
    if isinstance(fault, BrokenPipeError):
        return _failed(141, "output closed early (broken pipe); the command ran to its end and wrote its files", False)
    reason = fault.strerror if isinstance(fault, OSError) and fault.strerror else one_line(fault)
    return _failed(1, f"cannot write to stdout ({reason}); the command ran to its end and wrote its files", False)


def _run(argv: list[str], debug: bool) -> int:
    try:
        with warnings.catch_warnings():
            if not debug:
                warnings.simplefilter("ignore")
            args = build_parser().parse_args(argv)
            _check_environment(args.command)
            status = args.func(args)
        return _failed(*Signals.stopped(None), debug) if Signals.seen and status != 128 + Signals.seen else status
    except KeyboardInterrupt as err:
        return _failed(*Signals.stopped(err), debug)
    except InputError as err:
        return _failed(2, str(err), debug)
    except AuvdockError as err:
        return _failed(1, str(err), debug)
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        return _failed(1, f"{where}{err.strerror or one_line(err)}", debug)
    except SystemExit as err:  # argparse's --help
        return err.code if isinstance(err.code, int) else 1
    except Exception as err:
        if Signals.seen:
            return _failed(*Signals.stopped(err), debug)
        return _failed(1, f"internal error: {type(err).__name__}: {one_line(err)} (run with --debug for the traceback)", debug)


if __name__ == "__main__":
    sys.exit(main())
