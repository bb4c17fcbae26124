"""Shared paths: the repository (scenes, README) and the command line built from it
(`cargo build --release`; GRASP_HARNESS_BIN overrides), whose bytes the package must match."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import List

import pytest

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenes" / "default.toml"
CLI = Path(os.environ.get("GRASP_HARNESS_BIN", REPO / "target" / "release" / "grasp-harness"))


def cli(*args: str, ok: bool = True) -> subprocess.CompletedProcess:
    """Runs the command line; with `ok`, requires exit 0."""
    if not CLI.exists():
        pytest.fail(f"{CLI} is missing: run `cargo build --release` first")
    p = subprocess.run([str(CLI), *args], capture_output=True, text=True, cwd=REPO)
    if ok and p.returncode != 0:
        pytest.fail(f"{CLI} {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p


def error_line(p: subprocess.CompletedProcess) -> str:
    """The CLI's `error: ...` line without its prefix."""
    lines: List[str] = [x for x in p.stderr.splitlines() if x.startswith("error: ")]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    return lines[0][len("error: "):]
