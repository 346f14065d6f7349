#!/usr/bin/env python3
"""Check that the workspace's `rust-version` is at least every dependency's declared
minimum (from `cargo metadata`): the true minimum toolchain cannot be lower than the
highest of them, and this machine has one toolchain only, so this is the check the test
command can make."""
from __future__ import annotations

import json
import subprocess
import sys


def version(v: str) -> tuple[int, ...]:
    return tuple(int(x) for x in (v.split(".") + ["0", "0"])[:3])


def main() -> None:
    meta = json.loads(subprocess.check_output(["cargo", "metadata", "--format-version", "1", "--locked"]))
    members = set(meta["workspace_members"])
    ours = {version(p["rust_version"]) for p in meta["packages"] if p["id"] in members and p.get("rust_version")}
    if len(ours) != 1:
        sys.exit(f"the workspace's packages declare different rust-versions: {sorted(ours)}")
    declared = ours.pop()
    deps = [(version(p["rust_version"]), p["name"]) for p in meta["packages"] if p["id"] not in members and p.get("rust_version")]
    need, who = max(deps)
    if need > declared:
        sys.exit(f"rust-version {'.'.join(map(str, declared))} is below {who}'s {'.'.join(map(str, need))}")
    print(f"rust-version {'.'.join(map(str, declared))}: no dependency declares more (highest: {who} {'.'.join(map(str, need))})")


if __name__ == "__main__":
    main()
