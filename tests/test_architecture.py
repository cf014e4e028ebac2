"""The package's shape: layers that import one way, no import cycles, short modules, and no
behaviour-changing numeric literal hidden in the pipeline's function bodies."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "houseditto"

LAYERS = {  # a module may import modules of its own layer or lower ones, never a higher one
    0: ("conventions", "types", "robot", "errors", "io_utils", "outputs", "logs", "geometry", "scan_io",
        "workers", "threads"),
    1: ("sim", "assets", "models", "weights", "validation_source"),
    2: ("pipeline",),
    3: ("export", "viz"),
    4: ("data", "train", "eval"),
    5: ("app", "api", "speed", "cli", "__main__"),
}
MAX_LINES = 400
ALLOWED_LITERALS = {0, 1, 2, -1}
TINY = 1e-6
SHAPE_CALLS = {"reshape", "zeros", "ones", "empty", "full", "eye"}


def _modules() -> dict[str, Path]:
    out = {}
    for f in (SRC / PACKAGE).rglob("*.py"):
        out[".".join(f.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")] = f
    return out


def _layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else ""
    for rank, names in LAYERS.items():
        if top in names:
            return rank
    raise AssertionError(f"{module}: not assigned to a layer in tests/test_architecture.py")


def _imports(module: str, path: Path, modules: dict) -> set[str]:
    """Package modules ``module`` imports (at module level or inside functions)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module and name != PACKAGE:
                found.add(name)
    return found


def test_no_module_imports_a_higher_layer_and_no_import_cycle():
    modules = _modules()
    graph = {m: _imports(m, f, modules) for m, f in modules.items()}
    upward = [f"{m} -> {t}" for m, ts in graph.items() for t in ts if _layer(t) > _layer(m)]
    assert not upward, "imports of a higher layer:\n" + "\n".join(sorted(upward))
    # a cycle: some module reaches itself (depth-first search with colours)
    state: dict[str, int] = {}
    cycles = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cycles.append(" -> ".join([*path[path.index(t):], t]))
            elif t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_pipeline_imports_no_training_evaluation_export_or_viewer_code():
    modules = _modules()
    bad = [f"{m} -> {t}" for m, f in modules.items() if m.startswith(f"{PACKAGE}.pipeline")
           for t in _imports(m, f, modules) if t.split(".")[1] in ("train", "eval", "export", "viz", "data", "app")]
    assert not bad, "\n".join(bad)


def test_no_module_is_longer_than_the_limit():
    long = {m: n for m, f in _modules().items() if (n := len(f.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def _literals_in_function_bodies(tree: ast.AST) -> list[tuple[int, float]]:
    """Numeric literals inside functions (default values included), except 0, 1, 2, -1, tiny
    epsilons, and 3 as the dimension of space (in a tuple, a slice, or a shape argument)."""
    shape_threes = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Tuple):
            shape_threes |= {id(e) for e in node.elts}
        elif isinstance(node, ast.Slice):
            shape_threes |= {id(e) for e in (node.lower, node.upper) if e is not None}
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) in SHAPE_CALLS:
            shape_threes |= {id(a) for a in node.args}
    found = []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Constant) and type(node.value) in (int, float):
                v = node.value
                if v in ALLOWED_LITERALS or abs(v) <= TINY or (v == 3 and id(node) in shape_threes):
                    continue
                found.append((node.lineno, v))
    return found


@pytest.mark.parametrize("path", sorted((SRC / PACKAGE / "pipeline").rglob("*.py")), ids=lambda p: p.name)
def test_pipeline_thresholds_are_config_fields_not_literals(path):
    found = sorted(set(_literals_in_function_bodies(ast.parse(path.read_text()))))
    assert not found, f"{path.relative_to(SRC)}: numeric literals in function bodies (line, value): {found}"


def test_the_literal_rule_sees_what_it_should():
    code = ("def f(x, k=12):\n    y = x.reshape(-1, 3)[:, :3] + np.zeros(3)\n    z = (0, 3)\n"
            "    return x[x > 0.5], y, z, 1e-9, x[3]\n")
    assert sorted(v for _, v in _literals_in_function_bodies(ast.parse(code))) == [0.5, 3, 12]
