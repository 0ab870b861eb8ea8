"""The import arrows of docs/architecture.md, read from the source (every import statement,
those inside functions included): guidance imports nothing of control, sim or the
application; control nothing of sim or the application; sim nothing of the application.
The application is every module of auvdock/ itself (cli, scenarios, errors, campaign, ...);
auvdock.models is data and may be read from anywhere."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ("guidance", "control", "sim")
ALLOWED = {  # layer -> the layers of ours it may import
    "guidance": {"guidance", "models"},
    "control": {"control", "guidance", "models"},
    "sim": {"sim", "control", "guidance", "models"},
}
PENDING: set[tuple[str, str]] = set()  # (module, import) exceptions still to remove; none left


def imports(path: Path, package: str) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in the file; relative ones resolved in `package`."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            out.append((node.lineno, module))
    return out


def layer_of(module: str) -> str | None:
    """guidance/control/sim/models for our core and data, 'application' for the rest of auvdock, None if not ours."""
    parts = module.split(".")
    if parts[0] != "auvdock":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in (*CORE, "models") else "application"


def violations(layer: str) -> list[tuple[str, int, str]]:
    bad = []
    for path in sorted((ROOT / layer).glob("*.py")):
        package = f"auvdock.{layer}"
        for line, module in imports(path, package):
            target = layer_of(module)
            if target is not None and target not in ALLOWED[layer]:
                bad.append((str(path.relative_to(ROOT)), line, module))
    return bad


@pytest.mark.parametrize("layer", CORE)
def test_the_core_imports_only_downwards(layer):
    bad = [v for v in violations(layer) if (v[0], v[2]) not in PENDING]
    assert not bad, f"{layer} imports what it must not: {bad}"


def test_every_pending_exception_is_still_needed():
    """An exception above that no longer applies is removed from PENDING (the test says so)."""
    seen = {(v[0], v[2]) for layer in CORE for v in violations(layer)}
    assert seen >= PENDING, f"no longer needed, remove from PENDING: {PENDING - seen}"


def test_the_reader_sees_relative_and_nested_imports(tmp_path):
    """The check itself: a relative import two levels up, one inside a function."""
    f = tmp_path / "m.py"
    f.write_text("from ..errors import X\ndef g():\n    from auvdock.cli import main\n    import auvdock.sim.world\n")
    found = [m for _, m in imports(f, "auvdock.sim")]
    assert found == ["auvdock.errors", "auvdock.cli", "auvdock.sim.world"]
    assert [layer_of(m) for m in found] == ["application", "application", "sim"]
