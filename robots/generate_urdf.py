"""Write robots/mari2.urdf from hybrid_walk/mari2.py.

Usage: python robots/generate_urdf.py [--check]
"""

from __future__ import annotations

import argparse
import sys

from hybrid_walk.mari2 import URDF_PATH
from hybrid_walk.urdf import mari2_urdf


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--check", action="store_true", help="fail if the file is stale")
    args = parser.parse_args()
    text = mari2_urdf()
    if args.check:
        if not URDF_PATH.exists() or URDF_PATH.read_text() != text:
            print(f"{URDF_PATH} differs from the generator: run robots/generate_urdf.py")
            return 1
        return 0
    URDF_PATH.write_text(text)
    print(f"wrote {URDF_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
