#!/usr/bin/env python3
"""Copy the Rust blocks of examples/readme.rs (between its `README block` markers, one
indentation level removed) into the README's ```rust blocks, in order.

Edit the example (it compiles, `cargo fmt` formats it, the test command runs it), then
run this; `tests/readme.rs` fails while the two differ.
"""
from __future__ import annotations

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parent.parent


def example_blocks() -> list[str]:
    text = (ROOT / "examples" / "readme.rs").read_text()
    region = text.split("// ---- end of the README blocks")[0]
    parts = region.split("    // ---- README block ")[1:]
    out = []
    for p in parts:
        lines = p.split("\n")[1:]
        body = "\n".join(l[4:] if l.startswith("    ") else l for l in lines).rstrip()
        out.append(body + "\n")
    return out


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    blocks = iter(example_blocks())
    new = re.sub(r"```rust\n.*?```", lambda m: "```rust\n" + next(blocks) + "```", text, flags=re.S)
    readme.write_text(new)


if __name__ == "__main__":
    main()
