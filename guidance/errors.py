"""The core's exceptions (a leaf module: it imports nothing). guidance, control and sim
raise these; they sit in the lowest layer so that every layer above may import them, and
they speak of fields, never of the command line's flags: the application maps a field
to its flag (`auvdock.errors.fields_as_options`) or to a scenario key.

- `InputError`: bad input. `str(err)` is one line `where: key: why`.
- `FieldError`: a bad value of an object's field (`planner: nodes: method idvd needs 5
  to 400 nodes, got 3`).
- `ProblemError`: a value that makes the TPBVP ill-posed, named by the problem's field.
- `PlanError`: a valid problem that no planner solved.
- `RunError`: a run that cannot start or go on (no plan to fly, a state that cannot be
  posed).
"""

from __future__ import annotations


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


class FieldError(InputError):
    """A bad value of an object's field: `what: field: why` (the API's vocabulary)."""

    def __init__(self, what: str, field: str, why: str):
        super().__init__(what, field, why)

    @property
    def field(self) -> str:
        return self.key


class ProblemError(InputError):
    """A value that makes the TPBVP ill-posed; `key` names the offending field."""

    def __init__(self, key: str, why: str):
        super().__init__("", key, why)


class PlanError(AuvdockError):
    """A plan that could not be made."""


class RunError(AuvdockError):
    """The run cannot start or go on (no plan at all): one line, exit status 1."""
