"""The architecture holds: what may import what (layers, the master's rooms), no cycles, sizes.

Imports are read from the source (every ``import`` and ``from`` statement,
function-local ones included), so a forbidden import fails here even if it
sits in a branch no other test runs.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cosim", "joint_model", "vehicle_model")

#: layer -> the first-party layers it may import (besides itself)
ALLOWED = {
    "joint_model": set(),
    "vehicle_model": set(),
    "cosim.master": set(),
    "cosim.bus": {"cosim.master", "joint_model", "vehicle_model"},
    "cosim.analysis": {"cosim.bus", "cosim.master", "joint_model", "vehicle_model"},
    "cosim.studies": {"cosim.analysis", "cosim.bus", "cosim.master", "joint_model",
                      "vehicle_model"},
    "cosim.cli": {"cosim.studies", "cosim.analysis", "cosim.bus", "cosim.master"},
}
#: modules every layer may import: the version string
COMMON = {"cosim._version"}


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            yield ".".join(parts), path


def _imports(name: str, path: Path) -> set:
    """First-party modules imported by module ``name`` (relative imports resolved)."""
    is_pkg = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base if is_pkg else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names}   # "from pkg import module"
    known = {m for m, _ in _modules()}
    return {m for m in out if m in known and m != name}


def _layer(module: str) -> str | None:
    for layer in sorted(ALLOWED, key=len, reverse=True):
        if module == layer or module.startswith(layer + "."):
            return layer
    return None


GRAPH = {name: _imports(name, path) for name, path in _modules()}


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _layer(m)))
def test_imports_follow_the_layers(module):
    layer = _layer(module)
    bad = sorted(m for m in GRAPH[module] if m not in COMMON and _layer(m) != layer
                 and _layer(m) not in ALLOWED[layer] and not layer.startswith("cosim.cli"))
    if layer == "cosim.cli":     # the CLI may use every cosim layer, not the physics directly
        bad = sorted(m for m in GRAPH[module] if _layer(m) in ("joint_model", "vehicle_model"))
    assert not bad, f"{module} ({layer}) imports {bad}"


def test_master_imports_nothing_outside_the_master():
    for module, deps in GRAPH.items():
        if module.startswith("cosim.master"):
            outside = sorted(d for d in deps if not d.startswith("cosim.master"))
            assert not outside, f"{module} imports {outside}"


#: the master's rooms -> the rooms each may import (besides itself); "base" is the
#: master's top-level modules (errors, files, procstat); the package's __init__ is the
#: public API and may import every room
MASTER_ROOMS = {
    "base": set(),
    "sandbox": {"base"},
    "model": {"base"},
    "slaves": {"base", "model", "sandbox"},
    "system": {"base", "model", "sandbox"},
    "execution": {"base", "model", "slaves", "system", "sandbox"},
    "results": {"base", "model", "system", "execution", "sandbox"},
    "supervision": {"base", "model", "slaves", "system", "execution", "results", "sandbox"},
}


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[2] if len(parts) > 3 or (len(parts) == 3 and parts[2] in MASTER_ROOMS) \
        else "base"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH
                                          if m.startswith("cosim.master.")))
def test_master_rooms_follow_their_arrows(module):
    room = _room(module)
    assert room in MASTER_ROOMS, f"{module} is in a room the arrows do not name"
    bad = sorted(d for d in GRAPH[module] if d.startswith("cosim.master.")
                 and _room(d) != room and _room(d) not in MASTER_ROOMS[room])
    assert not bad, f"{module} (room {room}) imports {bad}"


def test_other_layers_use_only_the_masters_public_api():
    import cosim.master as master
    for name, path in _modules():
        if name.startswith("cosim.master") or not name.startswith("cosim"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                mod = node.module or ""
                if node.level:
                    mod = ".".join(name.split(".")[: -node.level + (path.name == "__init__.py")]
                                   + [mod])
                if mod == "cosim.master.process" and name.startswith("cosim.cli"):
                    continue                     # a command's process: the CLI's alone
                if mod.startswith("cosim.master."):
                    pytest.fail(f"{name} imports {mod}: import from cosim.master instead")
                if mod == "cosim.master":
                    missing = [a.name for a in node.names if a.name not in master.__all__]
                    assert not missing, f"{name} imports {missing}, not in cosim.master.__all__"
            elif isinstance(node, ast.Import):
                bad = [a.name for a in node.names if a.name.startswith("cosim.master.")]
                assert not bad, f"{name} imports {bad}: import from cosim.master instead"


def test_no_import_cycles():
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(GRAPH.get(m, ())):
            if d in GRAPH and not d.startswith(m + "."):   # a package may import its modules
                if state.get(d) == "open":
                    cycle = stack[stack.index(d):] + [d]
                    if not all(a.startswith(b + ".") or b.startswith(a + ".")
                               for a, b in zip(cycle, cycle[1:])):
                        pytest.fail("import cycle: " + " -> ".join(cycle))
                elif d not in state:
                    visit(d)
        stack.pop()
        state[m] = "done"
    for m in sorted(GRAPH):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("name, path", list(_modules()))
def test_module_sizes(name, path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    limit = 300 if name.startswith("cosim.cli") else 400
    assert lines <= limit, f"{path.relative_to(ROOT)} has {lines} lines (limit {limit})"


def test_pythonfmu_is_handled_in_one_module():
    """Only cosim.master.model.pythonfmu_rules looks at the generation tool or ends a process hard."""
    for name, path in _modules():
        if name == "cosim.master.model.pythonfmu_rules":
            continue
        text = path.read_text(encoding="utf-8")
        assert 'startswith("PythonFMU")' not in text, name
        assert "os._exit" not in text and "gc.disable" not in text, name


def test_the_studies_share_a_kernel_and_never_import_each_other_both_ways():
    """Issue 42: postcritical/ and compare/ imported each other; what every study's cases
    share is cosim.studies.kernel. A study may use another whole (compare runs the
    post-critical section, tune runs a comparison), never both ways."""
    def package(module):
        parts = module.split(".")
        return parts[2] if len(parts) > 3 and parts[:2] == ["cosim", "studies"] else None
    arrows = {(package(m), package(d)) for m, deps in GRAPH.items() for d in deps
              if package(m) and package(d) and package(m) != package(d)}
    both = sorted((a, b) for a, b in arrows if (b, a) in arrows and a < b)
    assert not both, f"studies importing each other: {both}"
    assert ("postcritical", "compare") not in arrows
