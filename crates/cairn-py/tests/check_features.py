"""Builds the extension as maturin does (`cargo rustc -p cairn-py --features python`) and checks that it reused
the test build's artifacts: after `cargo test --workspace`, it may compile only what the test build does not have
(PyO3, NumPy's bindings), the crates whose features differ on purpose (cairn-run-dir's and cairn-train's test-only
`fault-injection`, cairn-py's `python`) and cairn-report, which depends on cairn-run-dir (seconds, all of them). If it compiled anything else (burn, say, 20 minutes on CI's two cores),
the feature-alignment lists of crates/cairn-py/Cargo.toml have drifted: it names what was rebuilt and exits 1.

Run from the repository root after `cargo test --workspace`: `python3 crates/cairn-py/tests/check_features.py`.
"""

from __future__ import annotations

import re
import subprocess
import sys

EXTENSION_BUILD = [
    "cargo", "rustc", "--features", "python", "--features", "pyo3/extension-module",
    "--manifest-path", "crates/cairn-py/Cargo.toml", "--lib", "--crate-type", "cdylib",
]
REBUILT_ON_PURPOSE = {"cairn-py", "cairn-train", "cairn-run-dir", "cairn-report"}


def workspace_packages() -> set[str]:
    """Every package of `cargo test --workspace`'s build."""
    out = subprocess.run(
        ["cargo", "tree", "--workspace", "-e", "normal,build,dev", "--prefix", "none", "-f", "{p}"],
        check=True, capture_output=True, text=True,
    ).stdout
    return {line.split()[0] for line in out.splitlines() if line.strip()}


def main() -> int:
    shared = workspace_packages()
    build = subprocess.run(EXTENSION_BUILD, capture_output=True, text=True)
    sys.stderr.write(build.stderr)
    if build.returncode != 0:
        return build.returncode
    compiled = set(re.findall(r"^\s*Compiling (\S+) v", build.stderr, flags=re.MULTILINE))
    drifted = sorted((compiled & shared) - REBUILT_ON_PURPOSE)
    if drifted:
        print(
            "The extension's build recompiled packages the test build already had: "
            + ", ".join(drifted)
            + ". Their units differ between `cargo test --workspace` and `cargo rustc -p cairn-py --features "
            "python` (features, or a package used both by a proc macro and by normal code): extend the "
            "feature-alignment lists of crates/cairn-py/Cargo.toml (docs/python.md, \"Tests\").",
            file=sys.stderr,
        )
        return 1
    print(f"the extension reused the test build: it compiled only {sorted(compiled) or 'nothing'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
