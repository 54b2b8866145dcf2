"""The import graph is one-way: each layer of the library imports only the layers before it, and the library
never imports the study (read from the source with ast, so a lazy or function-level import counts too)."""
import ast
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.unit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: The layers, first to last; a module may import its own layer and those before it.
LAYERS = [
    ("solver.errors", "solver.runtime", "solver.atomic", "solver.arraytree", "solver.fields", "solver.yamlfile",
     "solver.mesh.tags"),
    ("solver.physics",),
    ("solver.mesh",),
    ("solver.alg",),
    ("solver.verification",),
    ("solver.collapse",),
    ("solver.io",),
    ("solver.cli", "solver.__main__", "solver"),
    ("study",),
]


def layer_of(module):
    for index, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes if p != "solver"):
            return index
    return len(LAYERS) - 2 if module == "solver" else None


def imports(path, module, known):
    """The modules that ``module`` imports (``from a import b`` imports ``a.b`` if that is a module)."""
    tree = ast.parse(open(path).read(), path)
    package = module if path.endswith("__init__.py") else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            for alias in node.names:
                yield f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base


def modules():
    for top in ("solver", "study"):
        for folder, _, files in os.walk(os.path.join(ROOT, top)):
            for name in files:
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    rel = os.path.relpath(path, ROOT)[:-3].replace(os.sep, ".")
                    yield path, rel[: -len(".__init__")] if rel.endswith(".__init__") else rel


def test_every_module_imports_only_its_own_and_earlier_layers():
    broken = []
    known = {module for _, module in modules()}
    for path, module in modules():
        own = layer_of(module)
        assert own is not None, f"{module} is in no layer of LAYERS"
        for target in imports(path, module, known):
            if not target.startswith(("solver", "study")) or target == module:
                continue
            if module == "solver" and target.startswith("solver."):
                continue    # the package's lazy public names (PEP 562) point into every layer
            layer = layer_of(target)
            if layer is not None and layer > own:
                broken.append(f"{module} (layer {own}) imports {target} (layer {layer})")
    assert not broken, "\n".join(broken)


def test_no_module_is_longer_than_500_lines():
    long = {module: n for path, module in modules() if (n := sum(1 for _ in open(path))) > 500}
    assert not long, long


def test_the_library_loads_neither_matplotlib_nor_snakemake():
    known = {module for _, module in modules()}
    found = [f"{module} imports {target}" for path, module in modules() if module.startswith("solver")
             for target in imports(path, module, known) if target.split(".")[0] in ("matplotlib", "snakemake")]
    assert not found, found


def test_what_the_snakefile_imports_starts_no_mpi():
    """The Snakefile's imports (the config check, the study's run lists) load neither DOLFINx nor mpi4py.

    On SLURM the snakemake process of a job runs inside an srun step; an MPI library initialised there
    takes the step's PMIx rank, and every job's own MPI_Init then fails ("MPI_Init_thread on a NULL
    communicator": measured when solver.alg.settings imported the DOLFINx-based augmentation module).
    """
    code = ("import sys; import solver.collapse.config, solver.errors, study.speed_vs_error, study.hard_cases, "
            "study.figures; print(sorted(m for m in ('dolfinx', 'mpi4py', 'petsc4py') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": ROOT}).stdout.strip()
    assert out == "[]", out
