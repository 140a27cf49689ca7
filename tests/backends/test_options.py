"""Options a backend does not act on are named, never silently ignored (issue 9)."""

from __future__ import annotations

import pytest

from taopdp.backends import BACKENDS, get_backend
from taopdp.backends.base import ignored_options
from taopdp.errors import UnsupportedError
from taopdp.formulations import get_formulation
from taopdp.plan import SolveOptions


@pytest.mark.parametrize("backend", [b for b in BACKENDS if "export_model" not in get_backend(b).honours])
def test_export_model_without_a_model_is_refused(sioux, tmp_path, backend):
    path = tmp_path / "m.lp"
    with pytest.raises(UnsupportedError, match="builds no MILP model"):
        get_backend(backend).solve(sioux, get_formulation("taop-dp"), SolveOptions(export_model=str(path)))
    assert not path.exists()


def test_ignored_options_are_named():
    enum = get_backend("enum")
    assert ignored_options(enum, SolveOptions()) == []
    assert ignored_options(enum, SolveOptions(seed=3, threads=2, time_limit=5)) == ["--threads", "--seed"]
    assert ignored_options(get_backend("highs"), SolveOptions(seed=3, threads=2, verbose=True)) == []


def test_every_backend_declares_what_it_honours():
    names = set(SolveOptions.__dataclass_fields__)
    for b in BACKENDS:
        honours = get_backend(b).honours
        assert honours <= names and "time_limit" in honours, b
