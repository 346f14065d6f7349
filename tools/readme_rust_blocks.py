#!/usr/bin/env python3
"""Copy the Rust blocks of examples/readme.rs into the ```rust blocks of README.md and of
the pages of docs/.

The example is one program: its blocks run in order and share their variables. Each
starts at a `// ---- from PAGE` marker (PAGE relative to the repository root, e.g.
`docs/control.md`) and the last ends at `// ---- end of the documentation blocks`; a
block's lines lose one indentation level. A page's ```rust blocks are, in order, the
example's blocks marked with that page. Only fences written exactly ```rust are
gathered.

Edit the example (it compiles, `cargo fmt` formats it, the test command runs it), then
run this; `tests/readme.rs` fails while a page and the example differ. With `--check`
nothing is written: the differences are printed and the exit status is 1 if there are
any.
"""
from __future__ import annotations

import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "readme.rs"
START = "// ---- from "
END = "// ---- end of the documentation blocks"
FENCE = re.compile(r"```rust\n(.*?)```", flags=re.S)


def pages() -> list[str]:
    """README.md, then every page of docs/ in name order (paths relative to the root)."""
    return ["README.md"] + sorted(
        p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").glob("*.md")
    )


def example_blocks() -> list[tuple[str, str]]:
    """The example's blocks as (page, body), in the example's order."""
    blocks: list[tuple[str, list[str]]] = []
    for line in EXAMPLE.read_text().split("\n"):
        stripped = line.strip()
        if stripped.startswith(END):
            break
        if stripped.startswith(START):
            blocks.append((stripped[len(START):].strip(), []))
        elif blocks:
            blocks[-1][1].append(line[4:] if line.startswith("    ") else line)
    else:
        raise SystemExit(f"{EXAMPLE}: no `{END}` marker")
    return [(page, "\n".join(body).strip("\n").rstrip() + "\n") for page, body in blocks]


def page_blocks(text: str) -> list[str]:
    return [m.group(1).rstrip() + "\n" for m in FENCE.finditer(text)]


def grouped() -> tuple[dict[str, list[str]], list[str]]:
    """The example's blocks by page, and what keeps them from being copied: a block
    marked with a file that is not a page, or a page whose count of Rust blocks is not
    the example's count for it."""
    by_page: dict[str, list[str]] = {page: [] for page in pages()}
    problems = []
    for page, body in example_blocks():
        if page not in by_page:
            problems.append(f"examples/readme.rs: a block for {page!r}, which is not a page")
            continue
        by_page[page].append(body)
    for page, want in by_page.items():
        have = len(page_blocks((ROOT / page).read_text()))
        if have != len(want):
            problems.append(f"{page}: {have} Rust blocks, examples/readme.rs has {len(want)} for it")
    return by_page, problems


def differences() -> list[str]:
    """What differs between the pages' Rust blocks and the example's, one line each."""
    by_page, problems = grouped()
    if problems:
        return problems
    out = []
    for page, want in by_page.items():
        for k, (have, w) in enumerate(zip(page_blocks((ROOT / page).read_text()), want), start=1):
            if have != w:
                out.append(f"{page}: Rust block {k} differs from examples/readme.rs")
    return out


def write() -> list[str]:
    """Copy the example's blocks into the pages; the problems that prevent it, if any."""
    by_page, problems = grouped()
    if problems:
        return problems
    for page, bodies in by_page.items():
        path = ROOT / page
        text = path.read_text()
        it = iter(bodies)
        new = FENCE.sub(lambda m: "```rust\n" + next(it) + "```", text)
        if new != text:
            path.write_text(new)
    return []


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 on a difference")
    args = parser.parse_args()
    problems = differences() if args.check else write()
    for p in problems:
        print(p, file=sys.stderr)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
