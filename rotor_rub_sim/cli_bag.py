"""``rotor-rub-sim bag info`` and ``bag recover``: integrity report and salvage of a bag.

Bag errors (missing, empty, not MCAP, damaged) print one line and exit 2.
"""
from __future__ import annotations

import json
import sys

EXIT_BAD_INPUT = 2


def bag_error(exc) -> int:
    print(f"rotor-rub-sim: error: {exc}", file=sys.stderr)
    return EXIT_BAD_INPUT


def cmd_bag_info(args) -> int:
    """Report of a bag; every chunk CRC is checked, damage is listed and exits 2."""
    from rotor_rub_sim.bag.info import bag_info, continuity, damage_lines, info_text, verify_bag
    from rotor_rub_sim.bag.metadata import BagError
    try:
        scans = verify_bag(args.bag)
        problems = damage_lines(scans)
        gaps = continuity(args.bag)
        if args.json:
            try:
                info = bag_info(args.bag)
            except BagError:
                info = None
            out = {"path": str(args.bag), "ok": not problems, "damage": problems,
                   "good_chunks": sum(len(s.chunks) for s in scans),
                   "continuity": {name: {**c.as_dict(), "gap_times_s": [
                       [g.after_ns * 1e-9, g.before_ns * 1e-9] for g in c.gaps]}
                       for name, c in gaps.items()}}
            if info is not None:
                out.update({"files": [f.path for f in info.files],
                            "size_bytes": info.size_bytes, "message_count": info.message_count,
                            "start_ns": info.start_ns, "end_ns": info.end_ns,
                            "duration_ns": info.duration_ns, "chunk_count": info.chunk_count,
                            "compression": list(info.compression),
                            "topics": [{"name": t.name, "type": t.type,
                                        "count": info.topic_counts[t.name],
                                        "offered_qos_profiles": list(t.offered_qos),
                                        "type_description_hash": t.type_hash}
                                       for t in info.topics]})
            print(json.dumps(out))
        else:
            print(info_text(args.bag, scans, gaps), end="")
    except (BagError, FileNotFoundError, PermissionError) as exc:
        return bag_error(exc)
    if problems:
        return bag_error(f"{args.bag} is damaged ({len(problems)} problem(s) above); "
                          f"salvage it with `rotor-rub-sim bag recover {args.bag}`")
    return 0


def cmd_bag_recover(args) -> int:
    """Salvage a bag into a new one; the original is never written to."""
    from rotor_rub_sim.bag.metadata import BagError
    from rotor_rub_sim.bag.recover import recover, recovery_lines
    try:
        result = recover(args.bag, out=args.out)
    except (BagError, FileNotFoundError, PermissionError, OSError) as exc:
        return bag_error(exc)
    if args.json:
        print(json.dumps({"bag": str(args.bag), "out": str(result.out) if result.out else None,
                          "files": [{"file": r.path.name, "messages": r.message_count,
                                     "complete": r.complete, "salvaged": r.salvaged,
                                     "lost": r.lost, "damage": r.damage,
                                     "torn_bytes": r.torn_bytes} for r in result.files]}))
        return 0
    print("\n".join(recovery_lines(result)))
    return 0


__all__ = ["bag_error", "cmd_bag_info", "cmd_bag_recover"]
