"""The layers of src/pmstiff, from the import graph of every import statement (module and function level).

Bottom up: the foundation (errors, units, data) → core → machines (and the top-level façade) →
fea, io → view, explore → report → cli. An import points down this list or stays in its own
package (the foundation's modules may import each other); there is no cycle; an import inside a function stays there only when it defers a heavy
dependency that the importing module does not load anyway, and a comment says which.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "pmstiff"

#: Rank of each top-level part of the package; "" is the package's own __init__ (the façade).
RANK = {"errors": 0, "units": 0, "data": 0, "atomic": 0, "checks": 0, "deprecation": 0, "batches": 0, "kernel_cache": 0, "core": 1, "machines": 2, "": 2.5, "fea": 3, "io": 3, "identification": 3,
        "view": 4, "explore": 4, "report": 5, "cli": 6, "__main__": 7}
#: Third-party packages slow enough to import that a module may import a pmstiff module on first use
#: to keep them out of ``import pmstiff`` and ``pmstiff --help``.
HEAVY = {"pinocchio", "numba", "openseespy", "dask", "distributed", "pymoo", "meshcat", "xarray", "netCDF4",
         "sectionproperties", "shapely", "matplotlib"}


def _name(path: Path) -> str:
    parts = ["pmstiff", *path.relative_to(SRC).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_name(p): p for p in SRC.rglob("*.py")}
TREES = {m: ast.parse(p.read_text(encoding="utf-8")) for m, p in MODULES.items()}


def _resolve(name: str) -> str:
    while name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _targets(node, module: str) -> tuple[list[str], list[str]]:
    """(pmstiff modules, third-party top-level packages) that one import statement of ``module`` loads."""
    pkg = module.split(".") if MODULES[module].name == "__init__.py" else module.split(".")[:-1]
    if isinstance(node, ast.Import):
        ours = [_resolve(a.name) for a in node.names if a.name.split(".")[0] == "pmstiff"]
        return ours, [a.name.split(".")[0] for a in node.names if a.name.split(".")[0] != "pmstiff"]
    if node.level:
        base = ".".join(pkg[:len(pkg) - node.level + 1] + ([node.module] if node.module else []))
    elif (node.module or "").split(".")[0] == "pmstiff":
        base = node.module
    else:
        return [], [(node.module or "").split(".")[0]]
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else _resolve(base) for a in node.names], []


def _imports(module: str):
    """(import node, inside a function) for every import statement of ``module``."""
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                out.append((child, in_function))
            visit(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(TREES[module], False)
    return out


def _packages(module: str) -> list[str]:
    """The packages whose ``__init__`` runs before ``module``."""
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts)) if ".".join(parts[:i]) in MODULES]


GRAPH = {m: {t for node, _ in _imports(m) for t in _targets(node, m)[0]} - {m} for m in MODULES}
EAGER = {m: ({t for node, f in _imports(m) if not f for t in _targets(node, m)[0]} | set(_packages(m))) - {m}
         for m in MODULES}
THIRD = {m: {t for node, f in _imports(m) if not f for t in _targets(node, m)[1]} for m in MODULES}


def _loads(module: str) -> set[str]:
    """The heavy third-party packages that importing ``module`` loads."""
    seen, todo, heavy = set(), [module], set()
    while todo:
        m = todo.pop()
        if m not in seen:
            seen.add(m)
            heavy |= THIRD[m] & HEAVY
            todo += EAGER[m]
    return heavy


#: The core's own chain, bottom up (issue 25): a core module imports from its own subpackage or one below;
#: ``core.mechanism`` and ``core.summary`` sit on top of all of them.
CORE_RANK = {"spatial": 1.1, "elasticity": 1.2, "description": 1.3, "kinematics": 1.4, "stiffness": 1.5,
             "loads": 1.6, "modes": 1.7, "machining": 1.8, "summary": 1.85, "mechanism": 1.9}


def _rank(module: str) -> tuple[str, float]:
    parts = module.split(".")
    if parts[1:2] == ["core"] and len(parts) > 2:
        return f"core.{parts[2]}", CORE_RANK[parts[2]]
    part = parts[1] if len(parts) > 1 else ""
    return part, RANK[part]


def test_every_core_module_sits_in_a_ranked_subpackage():
    """Nothing flat in core but the two modules on top (the 0.3 layout had 33 flat modules)."""
    flat = {p.stem for p in (SRC / "core").glob("*.py")} - {"__init__"}
    assert flat == {"mechanism", "summary"}
    assert {p.parent.name for p in (SRC / "core").glob("*/__init__.py")} == set(CORE_RANK) - flat


def test_every_part_has_a_rank():
    assert not {m.split(".")[1] for m in MODULES if "." in m} - set(RANK)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down(module):
    part, rank = _rank(module)
    wrong = sorted(t for t in GRAPH[module] if _rank(t)[1] > rank or (_rank(t)[0] != part and _rank(t)[1] == rank > 0))
    assert not wrong, f"{module} (rank {rank}) imports {wrong}: not below it"


def test_no_import_cycle():
    """Tarjan's strongly connected components of the whole graph: every component is one module."""
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def connect(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(GRAPH[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
                on.discard(component[-1])
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            connect(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_graph_sees_function_level_imports():
    """The graph is built from every statement: the paper machine's FE module's first-use import of the
    Pinocchio model."""
    assert "pmstiff.machines.upr_pru.model" in GRAPH["pmstiff.fea.paper"]
    assert "pmstiff.machines.upr_pru.model" not in EAGER["pmstiff.fea.paper"]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_function_level_imports_defer_a_heavy_dependency(module):
    """pmstiff's modules, the standard library and light packages are imported at the top, unless a
    pmstiff module waits for first use to keep a heavy package (HEAVY) out; a heavy package itself may
    wait too. Either way the module must not load it anyway, and a comment says which it is."""
    lines = MODULES[module].read_text(encoding="utf-8").split("\n")
    own = _loads(module)
    for node, in_function in _imports(module):
        ours, theirs = _targets(node, module)
        if not in_function:
            continue
        where = f"{module}:{node.lineno}"
        light = [t for t in theirs if t not in HEAVY]
        assert not light, f"{where} imports {light} inside a function: import it at the top"
        deferred = set(theirs).union(*(_loads(t) for t in ours)) - own
        assert deferred, f"{where} imports {ours + theirs} inside a function but defers nothing heavy; import it at the top"
        said = lines[node.lineno - 1] + lines[node.lineno - 2]
        assert "# deferred:" in said, f"{where}: say which dependency it defers ({sorted(deferred)})"


def test_core_names_no_machine():
    words = ("upr_pru", "2upr", "gough", "stewart", "tricept", "exechon", "delta", "3-rps", "3-prs")
    for path in (SRC / "core").rglob("*.py"):
        text = path.read_text(encoding="utf-8").lower()
        assert not [w for w in words if w in text], path.name
