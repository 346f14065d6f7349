"""Every Python block of README.md and of the pages of docs/ runs as written: the blocks
of one page in order, in one namespace of their own, from the repository root.

The Rust blocks of the same pages are `examples/readme.rs` (`tests/readme.rs` checks the
copies; the test command runs the example). Shell blocks and blocks without a language
(command lines, printed output, file trees) are shown, not run; a fence of any other
language fails `test_every_code_block_is_a_known_kind`, so that a new kind of block is
given a test before it is shown.
"""

from __future__ import annotations

import os
import pathlib
import re

import matplotlib
import pytest

matplotlib.use("Agg")

from conftest import ROOT  # noqa: E402

# The fences the documentation uses: rust (compiled and run through examples/readme.rs),
# python (run here), sh and none (shown only).
KINDS = {"rust", "python", "sh", ""}
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```", flags=re.S | re.M)


def pages() -> list[pathlib.Path]:
    """README.md, then every page of docs/ in name order."""
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def python_blocks(page: pathlib.Path) -> list[str]:
    return PYTHON_BLOCK.findall(page.read_text(encoding="utf-8"))


def name(page: pathlib.Path) -> str:
    return page.relative_to(ROOT).as_posix()


def fences(page: pathlib.Path) -> list[tuple[int, str]]:
    """(line number, language) of every opening fence of a page."""
    out = []
    inside = False
    for k, line in enumerate(page.read_text(encoding="utf-8").split("\n"), start=1):
        if line.lstrip().startswith("```"):
            if not inside:
                out.append((k, line.lstrip()[3:].strip()))
            inside = not inside
    assert not inside, f"{name(page)}: a code block is not closed"
    return out


def test_every_code_block_is_a_known_kind() -> None:
    unknown = [
        f"{name(page)}:{line}: ```{kind}"
        for page in pages()
        for line, kind in fences(page)
        if kind not in KINDS
    ]
    assert not unknown, f"code blocks no test runs: {unknown}"


def test_the_python_quick_starts_have_blocks() -> None:
    # A guard on the pattern: the pages known to show Python do have blocks to run.
    assert len(python_blocks(ROOT / "README.md")) >= 1
    assert len(python_blocks(ROOT / "docs" / "python.md")) >= 3


@pytest.mark.parametrize(
    "page", [p for p in pages() if python_blocks(p)], ids=name
)
def test_python_blocks_run(page: pathlib.Path) -> None:
    namespace: dict[str, object] = {}
    cwd = os.getcwd()
    (ROOT / "target").mkdir(exist_ok=True)  # where the blocks write their files
    os.chdir(ROOT)
    try:
        for k, block in enumerate(python_blocks(page), start=1):
            exec(compile(block, f"{name(page)} (Python block {k})", "exec"), namespace)
    finally:
        os.chdir(cwd)
