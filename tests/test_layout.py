"""The package's layout: no import circle, no private name imported across modules, and
the moved modules' old names still importable (with a DeprecationWarning) for one release.

The import graph is read from the sources (every import statement, at module level and
inside functions), so a circle hidden behind a function-level import fails here too; and
each module is imported first in a fresh interpreter, as a script or a worker would."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path


PACKAGE = Path(__file__).resolve().parents[1] / "skijump_pin"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    if level == 0:
        return name or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _imports(module: str):
    """(imported module, names taken from it, line) of every import in `module`'s source."""
    path = MODULES[module]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, (), node.lineno
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, path.name == "__init__.py", node.level, node.module)
            plain = []
            for a in node.names:  # `from pkg import mod` imports the module pkg.mod
                if f"{target}.{a.name}" in MODULES:
                    yield f"{target}.{a.name}", (), node.lineno
                else:
                    plain.append(a.name)
            if plain:
                yield target, tuple(plain), node.lineno


def _graph() -> dict:
    """module -> the package's modules it imports (a package's own submodules excluded:
    `import skijump_pin.x` runs skijump_pin/__init__ first, which is no edge back)."""
    g = {}
    for m in MODULES:
        deps = set()
        for target, _, _ in _imports(m):
            while target and target not in MODULES:  # `import a.b.c` of a name inside a module
                target = target.rpartition(".")[0]
            if target and target != m and not m.startswith(target + "."):
                deps.add(target)
        g[m] = deps
    return g


def _cycle(graph: dict):
    """One import circle of `graph` as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == "open":
                return stack[stack.index(d):] + [d]
            if d not in state:
                found = visit(d)
                if found:
                    return found
        state[m] = "done"
        stack.pop()
        return None

    for m in sorted(graph):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_circle():
    cycle = _cycle(_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_no_private_name_is_imported_across_modules():
    offences = []
    for m in MODULES:
        for target, names, line in _imports(m):
            if target.startswith("skijump_pin") and target != m:
                offences += [f"{m}:{line} imports {target}.{n}" for n in names
                            if n.startswith("_") and not n.startswith("__")]
        tree = ast.parse(MODULES[m].read_text())
        aliases = {}  # local names bound to the package's modules
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                target = _resolve(m, MODULES[m].name == "__init__.py", node.level, node.module)
                for a in node.names:
                    if f"{target}.{a.name}" in MODULES:
                        aliases[a.asname or a.name] = f"{target}.{a.name}"
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases and node.attr.startswith("_") and not node.attr.startswith("__"):
                offences.append(f"{m}:{node.lineno} uses {aliases[node.value.id]}.{node.attr}")
    assert not offences, "\n".join(offences)


def test_every_module_imports_first_in_a_fresh_interpreter():
    """Each module as the first import of an interpreter: a circle that the order of
    imports hides shows up as an ImportError of a partly initialised module."""
    code = ("import importlib, sys\n"
            "failed = []\n"
            "for name in sys.argv[1:]:\n"
            "    for m in [k for k in sys.modules if k == 'skijump_pin' or k.startswith('skijump_pin.')]:\n"
            "        del sys.modules[m]\n"
            "    try:\n"
            "        importlib.import_module(name)\n"
            "    except Exception as e:\n"
            "        failed.append(f'{name}: {type(e).__name__}: {e}')\n"
            "print('\\n'.join(failed))\n"
            "sys.exit(1 if failed else 0)\n")
    names = [m for m in MODULES if not m.endswith("__main__")]
    r = subprocess.run([sys.executable, "-c", code, *names], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_the_old_module_names_import_the_moved_modules_with_a_warning():
    code = """
import sys, warnings
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    import skijump_pin.aerodynamics as old
    from skijump_pin import jobs as old_jobs_door   # not moved: no warning for it
    from skijump_pin import results as old_results
    from skijump_pin.formulations.reduced import build as old_build
import skijump_pin.physics.aerodynamics as new
from skijump_pin.outputs import results
from skijump_pin.ocp.formulations.reduced import build
assert old is new and old_results is results and old_build is build
assert new.__spec__.name == "skijump_pin.physics.aerodynamics", new.__spec__
msgs = [str(w.message) for w in caught if issubclass(w.category, DeprecationWarning)]
for old_name, new_name in [("aerodynamics", "physics.aerodynamics"), ("results", "outputs.results"),
                           ("formulations", "ocp.formulations")]:
    assert any(f"skijump_pin.{old_name} moved to skijump_pin.{new_name}" in m for m in msgs), msgs
assert not any("skijump_pin.jobs" in m for m in msgs), msgs
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
