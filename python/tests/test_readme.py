"""Every Python block of the README runs as written (in order, from the repository root)."""

from __future__ import annotations

import os
import re

import matplotlib

matplotlib.use("Agg")

from conftest import ROOT  # noqa: E402


def test_readme_python_blocks_run() -> None:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 2
    namespace: dict[str, object] = {}
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for block in blocks:
            exec(compile(block, "README.md", "exec"), namespace)
    finally:
        os.chdir(cwd)
