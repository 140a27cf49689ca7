"""The Python examples of README.md and the recipes of docs/extending.md run as written."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(doc: Path) -> list[str]:
    """The ```python fenced blocks of ``doc``, in order."""
    return re.findall(r"^```python\n(.*?)^```", doc.read_text(), flags=re.S | re.M)


def run_blocks(doc: Path, monkeypatch) -> types.ModuleType:
    """Execute every block of ``doc`` in one module namespace, from the repository root."""
    from taopdp.backends import BACKENDS, get_backend
    from taopdp.formulations import FORMULATIONS
    from taopdp.monitoring.policies import POLICIES

    monkeypatch.chdir(ROOT)
    saved = (dict(BACKENDS), dict(FORMULATIONS), dict(POLICIES))
    module = types.ModuleType(f"taopdp_docs_{doc.stem.replace('-', '_')}")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    blocks = python_blocks(doc)
    assert blocks, f"{doc} has no python block"
    try:
        for i, code in enumerate(blocks):
            exec(compile(code, f"{doc.name}[block {i + 1}]", "exec"), module.__dict__)
    finally:                                                # recipes register; leave no trace
        BACKENDS.clear()
        BACKENDS.update(saved[0])
        FORMULATIONS.clear()
        FORMULATIONS.update(saved[1])
        POLICIES.clear()
        POLICIES.update(saved[2])
        get_backend.cache_clear()
    return module


@pytest.mark.parametrize("doc", ["README.md", "docs/extending.md"])
def test_doc_examples_run(doc, monkeypatch, capsys):
    run_blocks(ROOT / doc, monkeypatch)
    assert capsys.readouterr().out.strip(), "the examples print their results"
