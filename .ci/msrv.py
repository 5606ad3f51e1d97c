#!/usr/bin/env python3
"""Checks that Cargo.toml's rust-version is no lower than the highest rust-version among
the locked dependencies (what `cargo metadata --locked` lists), and prints it."""
import json
import re
import subprocess
import sys


def version(text):
    parts = [int(part) for part in text.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


meta = json.loads(
    subprocess.run(
        ["cargo", "metadata", "--locked", "--format-version", "1"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
)
ours = next(p for p in meta["packages"] if p["name"] == "tomteach")
declared = ours.get("rust_version")
needed, by = max(
    (version(p["rust_version"]), p["name"])
    for p in meta["packages"]
    if p.get("rust_version") and p["name"] != "tomteach"
)
needed_text = ".".join(map(str, needed[:2] if needed[2] == 0 else needed))
if not declared or version(declared) < needed:
    sys.exit(
        f"Cargo.toml: rust-version {declared} is lower than {needed_text}, which {by} needs"
    )
print(declared)
