"""Checkpointing a running sweep: every finished point is appended to
``<out>.partial.jsonl``; a restart with the same definition continues from it.
"""
from __future__ import annotations

import json
from pathlib import Path

from rotor_rub_sim.studies.definition import SWEEP_FORMAT, SweepError


def canonical_json(obj) -> str:
    """One text per value (sorted keys, no spaces): checkpoint headers, definition keys."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


class Checkpoint:
    """Append-only JSON-lines file of finished points: a header line, then one line
    per point ``{"index", "record", "state"}``. Floats are written with repr, so
    they read back exactly; a torn last line (killed while writing) is ignored."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._fh = None

    def load(self, key: str) -> dict:
        if not self.path.exists():
            return {}
        done = {}
        with open(self.path) as fh:
            lines = fh.read().split("\n")
        try:
            header = json.loads(lines[0])
        except (json.JSONDecodeError, IndexError):
            return {}
        if header.get("key") != key:
            raise SweepError(f"{self.path} is the checkpoint of another sweep definition "
                             f"(key {header.get('key')} != {key}); delete it or restart")
        self.sessions = header.get("sessions", [])
        for line in lines[1:]:
            try:
                item = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(item, dict) and item.get("kind") == "session":
                self.sessions.append(item["session"])
            elif isinstance(item, dict) and item.get("kind") == "session_end":
                if self.sessions:
                    self.sessions[-1].update(item["session"])
            elif isinstance(item, dict) and "index" in item:
                done[int(item["index"])] = item
        return done

    def open(self, key: str, session: dict, fresh: bool) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fresh or not self.path.exists():
            with open(self.path, "w") as fh:
                fh.write(canonical_json({"key": key, "format": SWEEP_FORMAT}) + "\n")
        self._fh = open(self.path, "a")
        self._fh.write("\n")       # terminate a torn line left by a kill
        self.write({"kind": "session", "session": session})

    def write(self, item: dict) -> None:
        self._fh.write(json.dumps(item, separators=(",", ":")) + "\n")
        self._fh.flush()

    def close(self) -> None:
        if self._fh:
            self._fh.close()
            self._fh = None

    def remove(self) -> None:
        self.close()
        self.path.unlink(missing_ok=True)


def checkpoint_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".partial.jsonl")
