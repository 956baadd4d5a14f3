"""The package under test is the installed one, with its stubs, and the native module is the
stable-ABI build."""

import pathlib

import grasplab


def test_the_installed_package_is_imported_not_the_source_tree():
    here = pathlib.Path(grasplab.__file__).resolve()
    assert "site-packages" in here.parts, here
    native = pathlib.Path(grasplab._native.__file__)
    assert native.name.startswith("_grasplab.abi3."), native.name


def test_the_stubs_and_the_typing_marker_are_installed():
    folder = pathlib.Path(grasplab.__file__).parent
    assert (folder / "py.typed").is_file()
    stubs = (folder / "_grasplab.pyi").read_text(encoding="utf-8")
    for name in grasplab._native.__dict__:
        if not name.startswith("_") or name == "__version__":
            assert name in stubs, f"{name} has no stub"
