#!/usr/bin/env python3
"""Fails (exit 1) when ctest skipped a test that could have run on this machine.

Reads ctest's --output-junit file. A skipped test is expected only if it printed
"SKIPPED: missing <path>" (tests/test_support.h skip_missing, tests/browser/*.mjs) and <path>
really is absent here; any other skip (a path that exists, no reason) is a CI failure.
"""
import os
import re
import sys
import xml.etree.ElementTree as ET

MISSING = re.compile(r"^SKIPPED: missing (.+?)\s*$", re.M)


def main(junit: str) -> int:
    expected, unexpected = [], []
    for case in ET.parse(junit).getroot().iter("testcase"):
        if case.find("skipped") is None:
            continue
        name = case.get("name")
        out = case.findtext("system-out") or ""
        m = MISSING.search(out)
        if m and not os.path.exists(m.group(1)):
            expected.append(f"{name} (missing {m.group(1)})")
        else:
            why = f"{m.group(1)} exists" if m else "no 'SKIPPED: missing <path>' line"
            unexpected.append(f"{name}: {why}")
    for s in expected:
        print(f"check-skips: skipped here, as expected: {s}")
    for s in unexpected:
        print(f"check-skips: ERROR: skipped although it can run here: {s}")
    return 1 if unexpected else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
