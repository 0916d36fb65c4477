"""The layout rules of the module map (docs: modules), checked on the source (no imports run).

* no import cycle between SAQ modules, counting imports inside functions too (a lazy
  import still ties two modules together);
* the package direction: ``saq_plant.shared`` below everything, then the plant, the
  controller, the sweep package (plant <- controller <- sweep): no module imports one of
  a layer above its own;
* no module over ``MAX_MODULE_LINES`` lines, no folder with more than
  ``MAX_MODULES_PER_FOLDER`` modules side by side (split along the seams, group in
  subpackages);
* no private name (``_x``) imported from another module;
* the model core and the law registry import no ROS (rclpy, message packages).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = ("saq_plant", "saq_controller", "saq_sweep")
ROS_MODULES = ("rclpy", "rcl_interfaces", "std_msgs", "sensor_msgs", "rosgraph_msgs", "builtin_interfaces",
               "diagnostic_msgs")
#: Packages (and their submodules) that are ROS-free by the design card: the model core,
#: the law registry, the wire protocol and the steady-state rule are plain Python.
ROS_FREE_PACKAGES = ("saq_plant.model", "saq_plant.core", "saq_controller.laws", "saq_plant.shared.protocol",
                     "saq_plant.shared.errors", "saq_plant.shared.atomic",
                     "saq_sweep.analysis.windows", "saq_sweep.cli.common", "saq_sweep.nodes.road_drive", "saq_sweep.bound",
                     # pacing's bookkeeping; the entry points, which must import nothing heavy
                     # before the stop signals are deferred
                     "saq_plant.pacing", "saq_plant.shared.entry_points", "saq_plant.launch", "saq_controller.launch", "saq_sweep.launch")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        root = SRC / pkg
        for path in sorted((root / pkg).rglob("*.py")):
            rel = path.relative_to(root).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(module imported, names taken from it, line) for every import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    here = name.split(".") if is_pkg else name.split(".")[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((mod, [a.name for a in node.names], node.lineno))
    return out


def _edges() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for name, path in MODULES.items():
        for mod, names, _ in _imports(name, path):
            subs = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in MODULES]
            targets = subs if subs and len(subs) == len(names) else [mod]
            for t in targets:
                if t in MODULES and t != name:
                    graph[name].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_source_tree_is_found():
    assert "saq_plant.model.engine" in MODULES and "saq_controller.laws.registry" in MODULES and "saq_sweep.cli" in MODULES


def test_cycle_finder_finds_a_cycle():
    """The checker itself: a three-module ring and a self-contained pair are found."""
    ring = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(ring) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles():
    cycles = _cycles(_edges())
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


#: The layers, lowest first: a module may import its own layer and the ones below it.
LAYERS = ("saq_plant.shared", "saq_plant", "saq_controller", "saq_sweep")
MAX_MODULE_LINES = 600
MAX_MODULES_PER_FOLDER = 10


def layer_of(module: str) -> int:
    """Index in ``LAYERS`` of the most specific layer ``module`` belongs to."""
    best = [i for i, p in enumerate(LAYERS) if module == p or module.startswith(p + ".")]
    return max(best, key=lambda i: len(LAYERS[i]))


def direction_violations(graph: dict[str, set[str]]) -> list[str]:
    return [f"{a} imports {b}" for a in sorted(graph) for b in sorted(graph[a]) if layer_of(b) > layer_of(a)]


def test_direction_checker_finds_an_upward_import():
    graph = {"saq_plant.shared.protocol": {"saq_plant.model.params"}, "saq_plant.core": {"saq_plant.shared.cdr"},
             "saq_controller.node": {"saq_sweep.nodes.graph"}, "saq_sweep.cli": {"saq_controller.laws"}}
    assert direction_violations(graph) == ["saq_controller.node imports saq_sweep.nodes.graph",
                                           "saq_plant.shared.protocol imports saq_plant.model.params"]


def test_package_direction_shared_plant_controller_sweep():
    bad = direction_violations(_edges())
    assert not bad, "imports against the package direction:\n" + "\n".join(bad)


def test_no_module_over_the_line_limit():
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_no_folder_with_a_long_flat_run_of_modules():
    folders: dict[Path, list[str]] = {}
    for path in MODULES.values():
        if path.name not in ("__init__.py", "__main__.py"):
            folders.setdefault(path.parent, []).append(path.stem)
    crowded = {str(f.relative_to(SRC)): len(m) for f, m in folders.items() if len(m) > MAX_MODULES_PER_FOLDER}
    assert not crowded, f"folders with more than {MAX_MODULES_PER_FOLDER} modules: {crowded}"


def test_no_private_names_imported_across_modules():
    bad = []
    for name, path in MODULES.items():
        for mod, names, line in _imports(name, path):
            if mod.split(".")[0] in PACKAGES and mod != name:
                bad += [f"{path.relative_to(SRC)}:{line} imports {n} from {mod}"
                        for n in names if n.startswith("_") and not n.startswith("__")]
    assert not bad, "\n".join(bad)


ROS_FREE = sorted(m for m in MODULES if any(m == p or m.startswith(p + ".") for p in ROS_FREE_PACKAGES))


def test_ros_free_packages_exist():
    assert {"saq_plant.model.engine", "saq_plant.model.steady", "saq_controller.laws.registry"} <= set(ROS_FREE)


@pytest.mark.parametrize("name", ROS_FREE)
def test_model_core_and_laws_import_no_ros(name):
    ros = [f"line {line}: {mod}" for mod, _, line in _imports(name, MODULES[name]) if mod.split(".")[0] in ROS_MODULES]
    assert not ros, f"{name} imports ROS: {ros}"
