#!/usr/bin/env python3
"""Lists the library units without a test file beside them, and exits 1 when there is one.

A library unit is a source file named in a `mocap_add_library(... SRCS ...)` call of a
CMakeLists.txt in the repository; its test is `<unit>_test.cc` in the same folder (which may
hold the unit's tests among others' in one test target). The test command's style stage runs it.
Usage: scripts/units-without-tests.py
"""
import pathlib
import re
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
tracked = subprocess.run(["git", "-C", str(root), "ls-files", "CMakeLists.txt", "*/CMakeLists.txt"],
                         capture_output=True, text=True, check=True).stdout.split()
missing = []
for cmake in tracked:
    folder = (root / cmake).parent
    text = (root / cmake).read_text()
    for call in re.finditer(r"mocap_add_library\((.*?)\)", text, re.S):
        sources = re.search(r"SRCS(.*?)(DEPS|$)", call.group(1), re.S)
        for unit in (sources.group(1).split() if sources else []):
            if not unit.endswith(".cc"):
                continue
            test = folder / (unit[:-3] + "_test.cc")
            if not test.exists():
                missing.append(str((folder / unit).relative_to(root)))
for unit in missing:
    print(f"no test beside {unit} (expected {unit[:-3]}_test.cc)")
sys.exit(1 if missing else 0)
