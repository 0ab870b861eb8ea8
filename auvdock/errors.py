"""The project's exceptions, in one place: the core's (guidance/errors.py, a leaf module
that guidance, control and sim import) and the application's own, which name files and
flags. This module imports nothing of ours but guidance/errors.py.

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

from .guidance.errors import AuvdockError, FieldError, InputError, PlanError, ProblemError, RunError

__all__ = ["AuvdockError", "FieldError", "InputError", "OptionError", "PlanError", "ProblemError", "RunError", "ScenarioError", "fields_as_options"]


class ScenarioError(InputError):
    """A bad scenario value: `file: key: why`."""

    @property
    def file(self) -> str:
        return self.where


class OptionError(InputError):
    """A bad command-line option: `--option: why` (key may be empty)."""

    def __init__(self, option: str, why: str):
        super().__init__(option, "", why)


@contextlib.contextmanager
def fields_as_options(options: Mapping[str, str] | None = None) -> Iterator[None]:
    """A command line's view of the API's errors: a FieldError raised in the block becomes
    an OptionError naming the flag (`options[field]`, default `--field` with `_` as `-`)."""
    try:
        yield
    except FieldError as err:
        flag = (options or {}).get(err.field, "--" + err.field.replace("_", "-"))
        raise OptionError(flag, err.why) from None
