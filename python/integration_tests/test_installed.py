"""The package under test is the installed wheel, with its own library."""

import os
import sysconfig
from pathlib import Path

import spherize
import spherize.batch


def test_the_installed_package_and_its_own_library_are_used():
    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    assert Path(spherize.__file__).resolve().is_relative_to(site), spherize.__file__
    assert "SPHERIZE_LIBRARY" not in os.environ
    lib = Path(spherize.library_path()).resolve()
    assert lib == Path(spherize.__file__).resolve().parent / "libspherize.so"
    exe = Path(spherize.batch.command()).resolve()
    assert exe == (Path(sysconfig.get_path("scripts")) / "spherize").resolve()
