"""Checks that the wheel's build (`cargo rustc -p cairn-py --features python`, what maturin runs) turns on the same
features of every shared dependency as `cargo test --workspace`, so that the wheel reuses the test build's
artifacts instead of recompiling burn (crates/cairn-py/Cargo.toml, "Feature alignment"). Prints what differs and
exits 1 if anything does. Run from the repository root: `python3 crates/cairn-py/tests/check_features.py`.
"""

from __future__ import annotations

import subprocess
import sys

# The wheel's build lacks this test-only feature on purpose; only cairn-train and cairn-py recompile for it.
EXPECTED = {("cairn-train", "fault-injection")}


def features(*args: str) -> dict[str, set[str]]:
    """Package (name and version) to the features `cargo tree` shows turned on."""
    out = subprocess.run(
        ["cargo", "tree", *args, "--prefix", "none", "-f", "{p} {f}"],
        check=True, capture_output=True, text=True,
    ).stdout
    found: dict[str, set[str]] = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 2 or not parts[1].startswith("v"):
            continue
        listed = parts[2] if len(parts) > 2 and not parts[2].startswith("(") else ""
        found.setdefault(f"{parts[0]} {parts[1]}", set()).update(f for f in listed.split(",") if f)
    return found


def main() -> int:
    wheel = features("-p", "cairn-py", "--features", "python,pyo3/extension-module", "-e", "normal,build")
    tests = features("--workspace", "-e", "normal,build,dev")
    problems = []
    for package, on in sorted(wheel.items()):
        if package not in tests or tests[package] == on:
            continue
        name = package.split()[0]
        only_tests = {f for f in tests[package] - on if (name, f) not in EXPECTED}
        only_wheel = on - tests[package]
        if only_tests or only_wheel:
            problems.append(f"{package}: only in the test build {sorted(only_tests)}, only in the wheel {sorted(only_wheel)}")
    if problems:
        print("The wheel's build and `cargo test --workspace` turn on different features; the wheel would recompile "
              "them and what depends on them. Add them to the feature-alignment lists of crates/cairn-py/Cargo.toml:")
        print("\n".join(f"  {p}" for p in problems))
        return 1
    print(f"feature sets agree on the {len(wheel)} packages of the wheel's build")
    return 0


if __name__ == "__main__":
    sys.exit(main())
