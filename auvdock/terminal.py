"""The command line's process: the signals that stop it and its standard streams.

- `Signals`: SIGINT (Ctrl-C), SIGTERM and SIGHUP each raise KeyboardInterrupt, so every
  clean-up written for Ctrl-C runs for all three; the exit status is 128 + the signal's
  number (130, 143, 129) with one line (`Signals.stopped`).
- `Guarded`: sys.stdout and sys.stderr as the command line writes them: a closed pipe or
  a full device is remembered, never raised into the work (results are written anyway).
- `standard_streams()`: a standard descriptor the caller closed gets /dev/null, so no
  output file takes its number.
- `say`, `one_line`, `shortened`: the command line's messages, one line each.
auvdock/cli.py's `main` applies them; docs/cli.md lists the statuses.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys

SIGNALS = {"SIGINT": "interrupted", "SIGTERM": "terminated", "SIGHUP": "hung up"}
"""The signals that stop a command as Ctrl-C does (temporaries removed, results kept):
exit 128 + the signal's number (130, 143, 129)."""


CALLER_ENV = frozenset(os.environ)  # the variables the caller set (auvdock.cli.main adds RUST_LOG)


def say(message: str) -> None:
    """One line on stderr, prefixed like every message of the command line."""
    print(f"auvdock: {message}", file=sys.stderr, flush=True)


def one_line(err: BaseException) -> str:
    """An error's text on one line of at most 300 characters."""
    text = " ".join(str(err).split())
    return text if len(text) <= 300 else text[:297] + "..."


def shortened(text: str, limit: int = 40) -> str:
    """`text` cut to `limit` characters (an echoed value in a message)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Signals:
    """Ctrl-C, SIGTERM and SIGHUP as the program's own: each raises KeyboardInterrupt (so
    every clean-up of a Ctrl-C runs), and the first one is remembered here, seen even when
    a C extension turns the KeyboardInterrupt into another exception (pybind11 makes one
    during a module's initialisation an ImportError) or swallows it."""

    seen: signal.Signals | None = None

    @classmethod
    def handler(cls, signum, frame):
        cls.seen = cls.seen or signal.Signals(signum)
        raise KeyboardInterrupt

    @classmethod
    def install(cls) -> list[signal.Signals]:
        """Handle the signals of SIGNALS that have their default action (one a parent set to
        be ignored, such as nohup's SIGHUP, stays ignored); returns those handled."""
        mine = []
        for name in SIGNALS:
            sig = getattr(signal, name, None)
            default = signal.default_int_handler if name == "SIGINT" else signal.SIG_DFL
            if sig is not None and signal.getsignal(sig) is default:
                signal.signal(sig, cls.handler)
                mine.append(sig)
        return mine

    @classmethod
    def stopped(cls, err: BaseException | None) -> tuple[int, str]:
        """The exit status and line of a stop by signal (SIGINT if none was seen: a
        KeyboardInterrupt raised in-process); the exception's notes end the line."""
        sig = cls.seen or signal.SIGINT
        notes = "".join(f"; {n}" for n in getattr(err, "__notes__", ()))
        return 128 + sig, f"{SIGNALS[sig.name]}{'' if sig == signal.SIGINT else f' ({sig.name})'}{notes}"


class Guarded:
    """sys.stdout (or stderr) as the command line writes it: a reader that leaves (a closed
    pipe) or a full device never stops the work. The first fault is kept in `fault`, the
    stream is pointed at /dev/null (the exit flush is silent) and the rest is dropped. A
    stream the caller closed before the start (Python's None) takes everything silently."""

    def __init__(self, stream, fd: int):
        self.stream, self.fd, self.fault = stream, fd, None

    def _guard(self, method, *args):
        if self.fault is None and self.stream is not None:
            try:
                return method(*args)
            except (OSError, ValueError) as err:
                self.fault = err
                quiet(self.fd)
        return len(args[0]) if args else None

    def write(self, text: str):
        return self._guard(getattr(self.stream, "write", None), text)

    def flush(self) -> None:
        self._guard(getattr(self.stream, "flush", None))

    def isatty(self) -> bool:
        return self.stream is not None and self.fault is None and self.stream.isatty()

    def __getattr__(self, name):
        return getattr(self.stream, name)


def standard_streams() -> None:
    """A standard descriptor closed by the caller (`auvdock ... >&-`) gets /dev/null, so no
    file the command opens takes its number (and receives what is printed)."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            if os.open(os.devnull, os.O_RDWR) != fd:
                return


def quiet(fd: int) -> None:
    """After a fault on a standard stream: point it at /dev/null so later writes and the
    exit flush are silent."""
    with contextlib.suppress(OSError, ValueError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        os.close(null)
