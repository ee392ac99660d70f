"""The type stubs (python/sph/__init__.pyi, shipped in the wheel) name what the module has:
every class, function, method and property, and nothing it lacks."""

import ast
import pathlib

import sph


def stub_tree():
    path = pathlib.Path(sph.__file__).with_name("__init__.pyi")
    assert path.is_file(), f"{path} is missing from the installed package"
    assert path.with_name("py.typed").is_file()
    return ast.parse(path.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stubs_name_every_class_function_and_member():
    tree = stub_tree()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    runtime = public(sph.__all__)
    assert set(classes) | functions | {"__version__"} == runtime | {"__version__"}
    for name, node in classes.items():
        stubbed = public(
            m.name for m in node.body if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))
        )
        actual = public(dir(getattr(sph, name)))
        assert stubbed == actual, f"{name}: stub only {stubbed - actual}, module only {actual - stubbed}"


def test_every_public_member_has_a_docstring():
    for name in sph.__all__:
        obj = getattr(sph, name)
        if name == "__version__":
            continue
        assert obj.__doc__, name
        if isinstance(obj, type):
            for member in public(dir(obj)):
                assert getattr(obj, member).__doc__, f"{name}.{member}"
