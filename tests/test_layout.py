"""The layout shows the data flow: one job per module, layers that import downward only, one
exceptions module, exports that never share a name with a submodule, and an import that works
from the source tree without an editable install."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from tests.reference import import_graph as ig

ROOT = Path(__file__).resolve().parents[1]
#: source folder -> installed package
FOLDERS = {"hhc": "hhc", "models": "hhc.models", "controllers": "hhc.controllers"}
#: layer of each package: a module may import only from its own layer or lower ones
LAYERS = {
    "hhc.models": 1,
    "hhc.core": 2,
    "hhc.controllers": 3,
    "hhc.analysis": 4,
    "hhc.studies": 5,
    "hhc.plotting": 6,
    "hhc.cli": 7,
    "hhc.__main__": 7,
}
#: modules below every layer
FOUNDATION = {
    "hhc",
    "hhc.errors",
    "hhc.conventions",
    "hhc.defaults",
    "hhc.options",
    "hhc._validation",
    "hhc._toml",
    "hhc._files",
    "hhc._limits",
    "hhc._archive",
    "hhc._lazy",
    "hhc._threads",
    "hhc._collector",
    "hhc._memo",
}


SOURCES = ig.module_sources({ROOT / folder: pkg for folder, pkg in FOLDERS.items()})
GRAPH = ig.graph(SOURCES)
#: the top-level package's lazy exports (public name -> defining module)
TOP_EXPORTS = ig.lazy_exports({"hhc": SOURCES["hhc"]})["hhc"]


def _layer(module: str) -> int | None:
    for pkg, layer in LAYERS.items():
        if module == pkg or module.startswith(pkg + "."):
            return layer
    return None


def _layer_violations(module: str, imports: list[ig.Import]) -> list[str]:
    """What breaks the layers in ``module``'s imports (messages naming the statement)."""
    own = _layer(module)
    if own is None:
        if module not in FOUNDATION:
            return [f"{module} belongs to no layer"]
        own = 0
    out = []
    for imp in imports:
        if imp.target == "hhc":
            if not imp.names and own < LAYERS["hhc.cli"]:
                out.append(
                    f"{imp.where()}: a layer-{own} module imports the whole public API (every "
                    "layer); import from the module that defines the name"
                )
            unknown = [n for n in imp.names if not n.startswith("__") and n not in TOP_EXPORTS]
            if unknown:
                out.append(f"{imp.where()}: hhc exports no {unknown}")
        if imp.target in FOUNDATION:
            continue
        layer = _layer(imp.target)
        if layer is None:
            out.append(f"{imp.where()}: {imp.target} belongs to no layer")
        elif layer > own:
            out.append(f"{imp.where()}: layer {own} imports {imp.target} (layer {layer})")
    return out


@pytest.mark.parametrize("module", sorted(SOURCES), ids=str)
def test_layers_import_downward(module):
    """A module imports only from its layer, lower layers and the foundation modules
    (models know nothing of the plant, controllers nothing of studies, ...); function-level
    and TYPE_CHECKING imports count.  A name taken from the top-level package (``from hhc
    import simulate``) counts as an import of the module that defines it, and a bare ``import
    hhc`` (the whole public API, every layer) is refused below the command line."""
    assert _layer_violations(module, GRAPH[module]) == []


def test_layer_check_sees_the_top_level_namespace(tmp_path):
    """A lower layer reaching a higher one through the top-level package is caught: ``from
    hhc import simulate`` is an import of hhc.core.simulation, ``import hhc`` one of every
    layer; ``__version__`` and the foundation modules are fine anywhere."""
    path = tmp_path / "fake.py"
    path.write_text(
        "from hhc import simulate, __version__\nimport hhc\nfrom hhc import errors, defaults\n"
    )
    imps = ig.imports_of("hhc.models.fake", path, SOURCES, ig.lazy_exports(SOURCES))
    found = _layer_violations("hhc.models.fake", imps)
    assert len(found) == 2, found
    assert "layer 1 imports hhc.core.simulation (layer 2)" in found[0]
    assert "import hhc: a layer-1 module imports the whole public API" in found[1]
    imps = ig.imports_of("hhc.cli.fake", path, SOURCES, ig.lazy_exports(SOURCES))
    assert _layer_violations("hhc.cli.fake", imps) == []


@pytest.mark.parametrize("module", sorted(SOURCES), ids=str)
def test_every_module_declares_all(module):
    tree = ast.parse(SOURCES[module].read_text())
    names = {
        t.id
        for n in tree.body
        if isinstance(n, ast.Assign | ast.AnnAssign)
        for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
        if isinstance(t, ast.Name)
    }
    assert "__all__" in names, f"{module} has no __all__"


def test_exceptions_live_in_one_module():
    """Every exception class of the toolbox is defined in hhc/errors.py."""
    found = []
    for module, path in SOURCES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and any(
                isinstance(b, ast.Name) and (b.id.endswith("Error") or b.id == "Exception")
                for b in node.bases
            ):
                found.append(f"{module}.{node.name}")
    assert found and all(f.startswith("hhc.errors.") for f in found), found


def test_errors_are_builtins_too():
    from hhc import errors

    assert issubclass(errors.InputError, ValueError)
    assert issubclass(errors.ModelError, RuntimeError)
    assert issubclass(errors.RunError, RuntimeError)
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), errors.HHCError)


def test_only_plotting_imports_matplotlib():
    """Computation returns data, plotting takes data: only hhc.plotting (and the command line,
    which writes the figures) imports matplotlib."""
    for module, path in SOURCES.items():
        if module.startswith(("hhc.plotting", "hhc.cli")):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            assert not any(n.startswith("matplotlib") for n in names), module


def _packages():
    names = ["hhc", "hhc.models", "hhc.controllers"]
    for pkg in ("hhc", "hhc.models", "hhc.controllers"):
        mod = importlib.import_module(pkg)
        for info in pkgutil.walk_packages(mod.__path__, pkg + "."):
            if info.ispkg:
                names.append(info.name)
    return sorted(set(names))


@pytest.mark.parametrize("package", _packages(), ids=str)
def test_exports_never_share_a_submodule_name(package):
    """``hhc.compare`` is a function and stays one whatever was imported before: no package
    exports a name that is also one of its submodules."""
    mod = importlib.import_module(package)
    subs = {info.name for info in pkgutil.iter_modules(mod.__path__)}
    clash = sorted(set(getattr(mod, "__all__", [])) & subs)
    assert not clash, f"{package} exports {clash}, which are also submodules"


def test_top_level_exports_resolve_after_submodule_imports():
    code = (
        "import hhc.plotting.study, hhc.analysis.thrust, hhc.studies.comparison, hhc\n"
        "assert callable(hhc.compare) and callable(hhc.thrust_authority)\n"
        "assert callable(hhc.sweep) and callable(hhc.simulate)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_source_tree_import_without_an_editable_install():
    """``python -m pytest`` from the repository root puts ./hhc first on the path; without
    the editable finder (a non-editable install, or none) ``hhc.models`` and
    ``hhc.controllers`` must still resolve to ./models and ./controllers (through the links
    hhc/models and hhc/controllers, no import hook).  ``-S`` skips the site .pth files (the
    editable finder); the site-packages folder is added back by hand."""
    site = sysconfig.get_paths()["purelib"]
    code = (
        f"import sys; sys.path[:0] = [{str(ROOT)!r}, {site!r}]\n"
        "import hhc.models, hhc.controllers.registry, hhc.studies\n"
        "print(hhc.models.__file__)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-S", "-c", code], capture_output=True, text=True, cwd=ROOT
    )
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).resolve() == ROOT / "models" / "__init__.py"


# --- the public API ---------------------------------------------------------------------------

#: subpackages whose public names hhc re-exports
SUBPACKAGES = ("hhc.models", "hhc.core", "hhc.controllers", "hhc.analysis", "hhc.studies")


def test_every_exception_class_is_exported_from_hhc():
    import hhc
    from hhc import errors

    classes = {
        name
        for name, obj in vars(errors).items()
        if isinstance(obj, type)
        and issubclass(obj, Exception)
        and obj.__module__ == errors.__name__
    }
    assert classes == set(errors.__all__)
    assert sorted(classes - set(hhc.__all__)) == []
    assert all(getattr(hhc, name) is getattr(errors, name) for name in classes)


def test_top_level_names_are_their_subpackages_names():
    """One place per name: what ``hhc`` re-exports from a layer is the same object that layer's
    package exports (``hhc.simulate is hhc.core.simulate``)."""
    import hhc

    missing = []
    for name in hhc.__all__:
        obj = getattr(hhc, name)
        module = getattr(obj, "__module__", "") or ""
        pkg = next((p for p in SUBPACKAGES if module == p or module.startswith(p + ".")), None)
        if pkg is None:
            continue
        sub = importlib.import_module(pkg)
        if name not in sub.__all__ or getattr(sub, name) is not obj:
            missing.append(f"{name} ({module}) not exported by {pkg}")
    assert missing == []


def test_controller_classes_and_build_context_are_reachable_from_hhc_controllers():
    """Every class implementing a controller interface (hhc.controllers.base) is exported by
    hhc.controllers, with the registry's BuildContext and build_controller."""
    import hhc.controllers as pkg
    from hhc.controllers import base

    interfaces = tuple(
        obj
        for obj in vars(base).values()
        if isinstance(obj, type) and obj.__module__ == base.__name__
    )
    classes = set()
    for info in pkgutil.iter_modules(pkg.__path__, pkg.__name__ + "."):
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if (
                isinstance(obj, type)
                and obj.__module__ == mod.__name__
                and issubclass(obj, interfaces)
            ):
                classes.add(name)
    assert {"TMatrixController", "LQGController", "FlapLimitedAllocator"} <= classes
    assert sorted(classes - set(pkg.__all__)) == []
    assert {"BuildContext", "build_controller"} <= set(pkg.__all__)
    for name in pkg.__all__:
        assert getattr(pkg, name).__module__.startswith("hhc.controllers.")
