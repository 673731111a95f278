"""pytest plugin: COMPleib fixtures and marker (see :mod:`lmi_codesign.testing`)."""

from __future__ import annotations

import pytest

from . import compleib as _compleib


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "compleib(*names): run the test once per named COMPleib problem, with the "
        "plant as the argument 'compleib_plant'")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    marker = metafunc.definition.get_closest_marker("compleib")
    if marker is None or "compleib_plant" not in metafunc.fixturenames:
        return
    names = list(marker.args) or _compleib.names()
    metafunc.parametrize("compleib_plant", [_compleib.load(n) for n in names], ids=names)


@pytest.fixture
def compleib():
    """A loader ``compleib(name) -> Plant`` for the COMPleib problems shipped with the package."""
    return _compleib.load
