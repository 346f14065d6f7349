"""Writes the native module's docstrings (the Rust doc comments, as pyo3 exposes them)
into its hand-kept type stub, so that IDEs and ``help()`` on the stubs show the same text
as the Rust documentation.

    python tools/stub_docs.py          # rewrite python/opspace/_native.pyi in place
    python tools/stub_docs.py --check  # exit 1 if the stub's docstrings are out of date

Signatures stay hand-written (``mypy.stubtest`` checks them against the module); only
docstrings are generated. Dunder methods keep none.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import sys
from pathlib import Path
from typing import Any, Optional

STUB = Path(__file__).resolve().parent.parent / "python" / "opspace" / "_native.pyi"


def runtime_doc(obj: Any) -> Optional[str]:
    doc = getattr(obj, "__doc__", None)
    if not isinstance(doc, str) or not doc.strip():
        return None
    return inspect.cleandoc(doc)


def quoted(doc: str, indent: str) -> str:
    doc = doc.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    lines = doc.splitlines()
    if len(lines) == 1:
        return f'{indent}"""{lines[0]}"""'
    body = "\n".join((indent + line) if line else "" for line in lines[1:])
    return f'{indent}"""{lines[0]}\n{body}\n{indent}"""'


def offset(lines: list[str], lineno: int, col: int) -> int:
    """Character offset of (1-based line, UTF-8 byte column) in the joined text."""
    before = sum(len(line) for line in lines[: lineno - 1])
    return before + len(lines[lineno - 1].encode("utf-8")[:col].decode("utf-8"))


def render(text: str, module: Any) -> str:
    tree = ast.parse(text)
    lines = text.splitlines(keepends=True)
    edits: list[tuple[int, int, str]] = []

    def visit(node: ast.AST, owner: Any, depth: int) -> None:
        if not isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            return
        name = node.name
        obj = getattr(owner, name, None) if owner is not None else None
        if isinstance(node, ast.ClassDef):
            for child in node.body:
                visit(child, obj, depth + 1)
        doc = None if name.startswith("__") or obj is None else runtime_doc(obj)
        if isinstance(node, ast.ClassDef) and doc is not None and doc == runtime_doc(Exception):
            doc = None
        indent = "    " * (depth + 1)
        first = node.body[0]
        has_doc = (
            isinstance(first, ast.Expr)
            and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)
        )
        is_ellipsis = (
            isinstance(first, ast.Expr)
            and isinstance(first.value, ast.Constant)
            and first.value.value is Ellipsis
        )
        assert first.end_lineno is not None and first.end_col_offset is not None
        start = offset(lines, first.lineno, first.col_offset)
        end = offset(lines, first.end_lineno, first.end_col_offset)
        same_line = first.lineno == node.lineno or (
            isinstance(node, ast.FunctionDef) and first.lineno == (node.body[0].lineno) and text[start - 1] == " "
        )
        if has_doc:
            # Replace the existing docstring (and, with none to write, restore `...`).
            if len(node.body) == 1:
                line_start = text.rfind("\n", 0, start) + 1
                new = ("\n" + quoted(doc, indent)) if doc else " ..."
                colon = text.rfind(":", 0, line_start)
                edits.append((colon + 1, end, new))
            else:
                edits.append((start, end, quoted(doc, indent).lstrip() if doc else "..."))
                if not doc:
                    # Remove the now pointless `...` line before a real body.
                    line_start = text.rfind("\n", 0, start) + 1
                    line_end = text.find("\n", end) + 1
                    edits[-1] = (line_start, line_end, "")
        elif doc:
            if is_ellipsis and same_line:
                edits.append((start - 1, end, "\n" + quoted(doc, indent)))
            else:
                decorators = getattr(first, "decorator_list", [])
                at = offset(lines, decorators[0].lineno, 0) if decorators else start
                line_start = text.rfind("\n", 0, at) + 1
                edits.append((line_start, line_start, quoted(doc, indent) + "\n"))

    for node in tree.body:
        visit(node, module, 0)
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if out of date")
    args = parser.parse_args()
    module = importlib.import_module("opspace._native")
    current = STUB.read_text(encoding="utf-8")
    fresh = render(current, module)
    # Idempotent: a second pass changes nothing.
    assert render(fresh, module) == fresh, "stub_docs is not idempotent"
    if args.check:
        if fresh != current:
            print(f"{STUB}: docstrings out of date; run python tools/stub_docs.py", file=sys.stderr)
            return 1
        return 0
    if fresh != current:
        STUB.write_text(fresh, encoding="utf-8")
        print(f"updated {STUB}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
