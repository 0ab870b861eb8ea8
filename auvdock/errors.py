"""The project's exceptions, in one place (a leaf module: it imports nothing of ours).

- `InputError` and its kinds: bad input. `str(err)` is one line naming the file or the
  option, the key and why; the command line exits 2 and writes nothing.
- `FieldError`: a bad value handed to the Python API (a campaign's `trials`, ...), named
  by its field; the command line maps the field to its flag.
- `PlanError`: a valid problem that no planner solved (exit 1).
- `RunError`: a run that cannot start or go on (no plan to fly, a state that cannot be
  posed); exit 1.
A diverged run is not an exception: it ends with `ended = "diverged"` in its result.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping


class AuvdockError(Exception):
    """Every error the project raises on purpose."""


class InputError(AuvdockError, ValueError):
    """Bad input: the message is `where: key: why` on one line."""

    def __init__(self, where: str, key: str, why: str):
        where, key, why = (_printable(p) for p in (where, key, why))
        super().__init__(": ".join(p for p in (where, key, why) if p))
        self.where, self.key, self.why = where, key, why


def _printable(text: str) -> str:
    """One line a terminal shows as it is: control and format characters escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


class ScenarioError(InputError):
    """A bad scenario value: `file: key: why`."""

    @property
    def file(self) -> str:
        return self.where


class OptionError(InputError):
    """A bad command-line option or API argument: `--option: why` (key may be empty)."""

    def __init__(self, option: str, why: str):
        super().__init__(option, "", why)


class FieldError(InputError):
    """A bad value of an API object's field: `what: field: why` (the Python API's
    vocabulary). The command line names its own flag instead (`cli.as_option`)."""

    def __init__(self, what: str, field: str, why: str):
        super().__init__(what, field, why)

    @property
    def field(self) -> str:
        return self.key


class PlanError(AuvdockError):
    """A plan that could not be made."""


class RunError(AuvdockError):
    """The run cannot start or go on (no plan at all): one line, exit status 1."""


@contextlib.contextmanager
def fields_as_options(options: Mapping[str, str] | None = None) -> Iterator[None]:
    """A command line's view of the API's errors: a FieldError raised in the block becomes
    an OptionError naming the flag (`options[field]`, default `--field` with `_` as `-`)."""
    try:
        yield
    except FieldError as err:
        flag = (options or {}).get(err.field, "--" + err.field.replace("_", "-"))
        raise OptionError(flag, err.why) from None
