"""The READMEs' Python examples run as written (each file's blocks in order, in one
namespace), so that an API change that breaks them fails here and not on a reader's machine."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
#: The tracked docs that hold ```python blocks.
READMES = ["README.md", "cage_env/README.md"]


def blocks(path: str) -> list[str]:
    """The ```python blocks of ``path`` (relative to the repository), in order."""
    return BLOCK.findall((ROOT / path).read_text())


def test_every_doc_with_python_examples_is_run_here():
    tracked = subprocess.run(
        ["git", "ls-files", "*.md"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    if not tracked:
        pytest.skip("not a git checkout")
    assert {p for p in tracked if blocks(p)} == set(READMES)
    assert len(blocks("README.md")) >= 3 and len(blocks("cage_env/README.md")) >= 2


@pytest.mark.parametrize("path", READMES)
def test_a_readmes_python_examples_run(path):
    namespace: dict = {}
    for k, code in enumerate(blocks(path)):
        exec(compile(code, f"{path} block {k + 1}", "exec"), namespace)
