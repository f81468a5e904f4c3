#!/usr/bin/env python3
"""Write msg_configs/sros2/policy.xml from the topic contract (docs/security.md).

    .venv/bin/python scripts/make_sros2_policy.py [--check]

--check: exit 1 if the shipped file differs from what the contract gives (CI/test).
"""
import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from rotor_rub_sim.wire.sros2_policy import policy_xml  # noqa: E402

TARGET = REPO / "msg_configs" / "sros2" / "policy.xml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare, do not write")
    args = ap.parse_args()
    text = policy_xml()
    if args.check:
        same = TARGET.is_file() and TARGET.read_text(encoding="utf-8") == text
        print(f"{TARGET}: {'up to date' if same else 'differs from the contract'}")
        return 0 if same else 1
    TARGET.parent.mkdir(parents=True, exist_ok=True)
    TARGET.write_text(text, encoding="utf-8")
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
