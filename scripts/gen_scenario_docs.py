"""Regenerate docs/scenarios.md from the config models: ``python scripts/gen_scenario_docs.py [--check]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pliant.scenarios.schema_doc import render

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--check", action="store_true", help="exit 1 if the committed file is out of date")
    args = parser.parse_args()
    text = render()
    if args.check:
        current = DOC.read_text(encoding="utf-8") if DOC.is_file() else ""
        if current != text:
            print(f"{DOC} is out of date: run python scripts/gen_scenario_docs.py", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(text, encoding="utf-8")
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
