"""The package's import graph: which package may import which, and no cycle, counting every
import -- at module level, inside a function, under ``TYPE_CHECKING`` -- and
``importlib.import_module("twolink_pin....")`` with a literal name.

The layers, lowest first.  A package may import only the packages on its line (and itself):

    package      may import
    -----------  ---------------------------------------------------------------------
    root         -                          (errors, checks, numbers, work, _atomic, _signals, _figures)
    resources    -                          (urdf/: the shipped URDF files)
    model        root
    urdf_io      root model resources
    reference    root model urdf_io
    simulation   root model urdf_io reference
    api          root model urdf_io simulation   (twolink_pin/__init__.py: the public names)
    analysis     root model urdf_io reference simulation api
    control      root model urdf_io reference simulation api analysis
    identify     root model urdf_io reference simulation api analysis
    sweep        root model urdf_io reference simulation api analysis
    reproduce    root resources model urdf_io reference simulation api analysis control identify sweep
    viz          root model urdf_io simulation api reproduce
    benchmarks   root model urdf_io reference simulation api sweep reproduce
    cli          every package

Nothing below ``reproduce`` imports it: the paper's numbers, readings and springs live there.
``simulation`` imports ``reference`` for the closed form's constants and energies.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Folder of each top-level package of the install (pyproject's package-dir mapping).
FOLDERS = {"twolink_pin": ROOT / "twolink_pin", "twolink_pin.viz": ROOT / "viz",
           "twolink_pin.benchmarks": ROOT / "benchmarks", "twolink_pin.resources": ROOT / "urdf"}


def modules() -> dict[str, Path]:
    """Every module of the install, by dotted name."""
    out: dict[str, Path] = {}
    for package, folder in FOLDERS.items():
        for path in folder.rglob("*.py"):
            if package == "twolink_pin" and path.relative_to(folder).parts[0] in ("viz", "benchmarks"):
                continue
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (anywhere in its body)."""
    known = modules()
    graph: dict[str, set[str]] = {}
    for name, path in known.items():
        is_package = path.name == "__init__.py"
        package = name if is_package else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                    stem = f"{base}.{node.module}" if node.module else base
                else:
                    stem = node.module or ""
                names = [f"{stem}.{alias.name}" for alias in node.names] + [stem]
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr == "import_module" and node.args and isinstance(node.args[0], ast.Constant)
                  and isinstance(node.args[0].value, str)):
                names = [node.args[0].value]
            else:
                continue
            for target in names:
                resolved = _resolve(target, known)
                if resolved and resolved != name and not name.startswith(resolved + "."):
                    targets.add(resolved)  # a package importing its own parent package is not a cycle
        graph[name] = targets
    return graph


#: The root modules every layer shares.
ROOT_MODULES = {"twolink_pin.errors", "twolink_pin.checks", "twolink_pin.numbers", "twolink_pin.work",
                "twolink_pin._atomic", "twolink_pin._signals", "twolink_pin._figures"}
_BELOW_ANALYSIS = {"root", "model", "urdf_io", "reference", "simulation", "api"}
#: Package -> the packages it may import (the table of the module docstring).
ALLOWED: dict[str, set[str]] = {
    "root": set(),
    "resources": set(),
    "model": {"root"},
    "urdf_io": {"root", "model", "resources"},
    "reference": {"root", "model", "urdf_io"},
    "simulation": {"root", "model", "urdf_io", "reference"},
    "api": {"root", "model", "urdf_io", "simulation"},
    "analysis": _BELOW_ANALYSIS,
    "control": _BELOW_ANALYSIS | {"analysis"},
    "identify": _BELOW_ANALYSIS | {"analysis"},
    "sweep": _BELOW_ANALYSIS | {"analysis"},
    "reproduce": _BELOW_ANALYSIS | {"resources", "analysis", "control", "identify", "sweep"},
    "viz": {"root", "model", "urdf_io", "simulation", "api", "reproduce"},
    "benchmarks": {"root", "model", "urdf_io", "reference", "simulation", "api", "sweep", "reproduce"},
}
ALLOWED["cli"] = set(ALLOWED)


def layer(module: str) -> str:
    """The package of ``module`` in :data:`ALLOWED`: ``twolink_pin.simulation.batch.engine`` -> ``simulation``."""
    if module == "twolink_pin":
        return "api"
    if module in ROOT_MODULES:
        return "root"
    return module.split(".")[1]


def forbidden(graph: dict[str, set[str]]) -> list[str]:
    """Every import ``module -> target`` between two packages that :data:`ALLOWED` does not allow."""
    return sorted(f"{m} -> {t}" for m, targets in graph.items() for t in targets
                  if layer(m) != layer(t) and layer(t) not in ALLOWED[layer(m)])


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected group of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_graph_is_read():
    graph = import_graph()
    assert "twolink_pin.model.arm" in graph["twolink_pin.simulation.motion"]
    assert "twolink_pin.viz.live" in graph and "twolink_pin.benchmarks.suite" in graph


def test_cycles_are_found_when_there_are_some():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_every_package_is_in_the_table_and_the_docstring_shows_the_table():
    assert {layer(m) for m in import_graph()} == set(ALLOWED)
    rows = __doc__.split("-----------  ", 1)[1].split("\n\n", 1)[0].splitlines()[1:]
    shown = {}
    for row in rows:
        name, *allowed = row.split("(", 1)[0].split()
        shown[name] = set(ALLOWED) - {name} if allowed == ["every", "package"] else set(allowed) - {"-"}
    assert shown == ALLOWED


def test_only_the_allowed_edges():
    found = forbidden(import_graph())
    assert not found, "imports the layers do not allow:\n" + "\n".join(found)


def test_a_forbidden_edge_is_found():
    graph = {"twolink_pin.model.arm": {"twolink_pin.reproduce.runs", "twolink_pin.errors"},
             "twolink_pin.identify.validation": {"twolink_pin.analysis.lyapunov"},
             "twolink_pin.urdf_io.loading": {"twolink_pin"}}
    assert forbidden(graph) == ["twolink_pin.model.arm -> twolink_pin.reproduce.runs",
                                "twolink_pin.urdf_io.loading -> twolink_pin"]


def test_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(group) for group in found)


def test_the_core_does_not_import_the_analysis_package():
    # simulate_batch's time-step check lives below the analysis package, not inside it.
    code = "import sys, twolink_pin; print(sorted(m for m in sys.modules if m.startswith('twolink_pin.analysis')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]"
