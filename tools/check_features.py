#!/usr/bin/env python3
"""Checks that Cargo resolves the shared dependencies' features the same way for the
workspace's test build (`cargo test --workspace --all-features`, dev-dependencies
included) and for maturin's build of the Python extension alone (`-p opspace-pybind`).

When the two resolutions differ, maturin compiles every dependency whose features differ,
and everything above it (rapier, parry, the core), a second time. The extension crate
lists the features the test build adds (see `crates/pybind/Cargo.toml`); this check fails,
naming the package and the features, when a dependency change makes them differ again.
"""
import re
import subprocess
import sys


def resolve(args: list[str]) -> dict[tuple[str, str], set[str]]:
    out = subprocess.run(
        ["cargo", "tree", "--prefix", "none", "-f", "{p} [{f}]", *args],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    features: dict[tuple[str, str], set[str]] = {}
    for line in out.splitlines():
        m = re.match(r"(\S+) (\S+).*?\[(.*)\]", line.strip())
        if m:
            key = (m.group(1), m.group(2))
            features.setdefault(key, set()).update(f for f in m.group(3).split(",") if f)
    return features


def main() -> int:
    tests = resolve(["--workspace", "--all-features", "-e", "normal,build,dev"])
    wheel = resolve(["-p", "opspace-pybind", "-e", "normal,build"])
    differ = [
        f"{name} {version}: test build only {sorted(tests[k] - wheel[k])}, "
        f"wheel only {sorted(wheel[k] - tests[k])}"
        for k in sorted(wheel)
        if k in tests and tests[k] != wheel[k]
        for name, version in [k]
    ]
    if differ:
        print("features resolved differently for the tests and the wheel:", file=sys.stderr)
        for d in differ:
            print("  " + d, file=sys.stderr)
        return 1
    print(f"features: the wheel's {len(wheel)} packages resolve as in the test build")
    return 0


if __name__ == "__main__":
    sys.exit(main())
