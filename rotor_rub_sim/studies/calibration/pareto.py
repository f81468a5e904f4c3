"""Pareto fronts over the per-claim scores of the search candidates, and the evidence of
which claims are met together (docs/calibration.md, "what could not be met").

Two fronts, both over candidates without runaway or failure:

- the **front of claims met**: the sets of claims 1–7 met by some candidate that no other
  candidate's set contains (set inclusion; :func:`met_front`);
- the **score front**: candidates whose vector of seven claim penalties no other candidate
  dominates (each ≤, one <; :func:`nondominated`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rotor_rub_sim.studies.calibration.scoring import CLAIMS, claim_scores, claims_met, onset


def nondominated(points) -> list:
    """Indices of the rows of ``points`` (minimised) that no other row dominates; of equal
    rows only the first is kept."""
    pts = np.asarray(points, dtype=float)
    keep = []
    for i, p in enumerate(pts):
        le = np.all(pts <= p, axis=1)
        lt = np.any(pts < p, axis=1)
        dominated = np.any(le & lt)
        equal_before = np.any(np.all(pts[:i] == p, axis=1))
        if not dominated and not equal_before:
            keep.append(i)
    return keep


def usable(rec: dict) -> bool:
    pen = rec.get("penalties") or {}
    return bool(pen) and not rec.get("error") and not pen.get("runaway", 0.0)


def met_of(rec: dict) -> frozenset:
    return frozenset(c for c, ok in claims_met(rec["penalties"]).items() if ok)


def met_front(recs: list) -> list:
    """Maximal sets of claims met (no other candidate meets a strict superset), with how many
    candidates meet exactly that set and the best of them (lowest total score)."""
    groups: dict = {}
    for r in recs:
        groups.setdefault(met_of(r), []).append(r)
    sets = [s for s in groups if s and not any(s < t for t in groups)]
    out = []
    for s in sorted(sets, key=lambda s: (-len(s), sorted(s))):
        best = min(groups[s], key=lambda r: r["score"])
        out.append({"claims": sorted(s), "count": len(groups[s]), "best": _summary(best)})
    return out


def _summary(r: dict) -> dict:
    return {"id": r.get("id", r.get("stage")), "law": r["law"], "score": round(r["score"], 3),
            "claims": {c: round(v, 3) for c, v in claim_scores(r["penalties"]).items()},
            "critical_speeds": r.get("critical_speeds"), "labels": r.get("labels"),
            "forces": r.get("forces"), "x": r["x"]}


def five_claim_sets(recs: list, k: int = 5) -> list:
    """For every set of ``k`` of claims 1-7 (issue 19's target: 5 met by one set): the most
    of its claims one candidate meets, the best such candidate, and the smallest subset of
    it that no candidate meets together ("a&b", else "a&b&c", ...; None if every subset
    smaller than the set was met together somewhere). A set with a never-met subset is
    met by no candidate of the search, whatever the rest."""
    from itertools import combinations
    met = [met_of(r) for r in recs]
    out = []
    for claims in combinations(CLAIMS, k):
        want = frozenset(claims)
        counts = [len(m & want) for m in met]
        most = max(counts, default=0)
        best = min((r for r, c in zip(recs, counts) if c == most and most),
                   key=lambda r: r["score"], default=None)
        pair = next(("&".join(sub) for size in range(2, k) for sub in combinations(claims, size)
                     if not any(frozenset(sub) <= m for m in met)), None)
        out.append({"claims": list(claims), "most_met": most,
                    "best": best.get("id", best.get("stage")) if best else None,
                    "never_together": pair})
    return out


def evidence(recs: list) -> dict:
    """How often each claim is met, which pairs are met together, the largest set."""
    met = [met_of(r) for r in recs]
    joint = {f"{a}&{b}": int(sum(a in m and b in m for m in met))
             for i, a in enumerate(CLAIMS) for b in CLAIMS[i + 1:]}
    return {"candidates": len(met), "met": {c: int(sum(c in m for m in met)) for c in CLAIMS},
            "joint": joint, "never_together": [k for k, v in joint.items() if v == 0],
            "most_claims_at_once": max((len(m) for m in met), default=0),
            "five_claim_sets": five_claim_sets(recs)}


#: the claims the package default meets on the search grid (r0g19i9 since issue 19), and
#: those of the first pass's set it replaced
DEFAULT_MET = ("1", "2", "3", "5")
FIRST_PASS_MET = ("1", "2", "3")
KEPT = frozenset({"1", "2", "3"})   # issue 19's rule: a new default must keep claims 1-3


def _beating(valid: list, base) -> list:
    """Candidates that keep claims 1-3 and meet more claims than ``base``, best first."""
    return sorted((r for r in valid if KEPT <= met_of(r) and len(met_of(r)) > len(base)),
                  key=lambda r: r["score"])


def report(recs: list, first_pass: list | None = None, default_met=DEFAULT_MET) -> dict:
    """Fronts and evidence of this search (and of the first pass with it, if given); the
    candidates that beat the default, and the first pass's set (more claims met, claims
    1-3 kept)."""
    valid = [r for r in recs if usable(r)]
    scores = [[claim_scores(r["penalties"])[c] for c in CLAIMS] for r in valid]
    front = [valid[i] for i in nondominated(scores)] if valid else []
    base = frozenset(default_met)
    walls = [r["wall_s"] for r in recs if r.get("wall_s")]
    out = {"evaluated": len(recs), "usable": len(valid),
           "failed": sum(bool(r.get("error")) for r in recs),
           "runaway": sum(bool((r.get("penalties") or {}).get("runaway")) for r in recs),
           "wall_s_per_candidate": {"median": float(np.median(walls)) if walls else None,
                                    "mean": float(np.mean(walls)) if walls else None},
           "by_law": {law: sum(r["law"] == law for r in valid) for law in
                      sorted({r["law"] for r in valid})},
           "evidence": evidence(valid), "met_front": met_front(valid),
           "score_front_size": len(front),
           "score_front": [_summary(r) for r in sorted(front, key=lambda r: r["score"])[:50]],
           "default_claims": sorted(base),
           "beats_default": [_summary(r) for r in _beating(valid, base)],
           "first_pass_claims": list(FIRST_PASS_MET),
           "beats_first_pass": [_summary(r) for r in _beating(valid, FIRST_PASS_MET)]}
    if first_pass is not None:
        both = valid + [r for r in first_pass if usable(r)]
        out["with_first_pass"] = {"evidence": evidence(both), "met_front": met_front(both)}
    return out


def markdown_table(out: dict, key: str = "met_front") -> str:
    """The front of claims met as a markdown table (one row per maximal set)."""
    rows = ["| claims met | candidates | best (id, law) | score | ω₁, ω₂ rad/s |",
            "|---|---|---|---|---|"]
    for f in out[key]:
        b = f["best"]
        crit = ", ".join(f"{c:.0f}" for c in (b["critical_speeds"] or []))
        law = "printed" if b["law"].endswith("printed") else "penetration"
        rows.append(f"| {'+'.join(f['claims'])} | {f['count']} | {b['id']} ({law}) | "
                    f"{b['score']:.2f} | {crit} |")
    return "\n".join(rows)


def figure(recs: list, front: list, path: Path) -> str:
    """Left: a front of claims met (sets × claims, candidate counts). Middle: every usable
    candidate in the plane of its two forward critical speeds, marked by the claims it
    meets (the modal picture). Right: its first non-1T speed against ω₁."""
    from rotor_rub_sim.plots import figures as plots
    valid = [r for r in recs if usable(r) and len(r.get("critical_speeds") or ()) >= 2]
    fig = plots.new_figure(15.0, 4.8)
    ax0, ax1, ax2 = fig.subplots(1, 3, gridspec_kw={"width_ratios": [0.8, 1.2, 1.0]})
    mat = np.array([[c in f["claims"] for c in CLAIMS] for f in front], dtype=float)
    if len(mat):
        ax0.imshow(mat, cmap="Greens", vmin=0, vmax=1.3, aspect="auto")
        for i, f in enumerate(front):
            ax0.text(len(CLAIMS) - 0.4, i, f"{f['count']}", va="center", fontsize=8)
    ax0.set_xticks(range(len(CLAIMS)), [f"claim {c}" for c in CLAIMS], rotation=45, fontsize=8)
    ax0.set_yticks(range(len(front)), ["+".join(f["claims"]) for f in front], fontsize=8)
    ax0.set_title(f"Front of claims met ({len(valid)} candidates)", fontsize=9)
    groups = (("meets 1", lambda m: "1" in m, "C0", 3),
              ("meets 7", lambda m: "7" in m and "1" not in m, "C2", 2),
              ("meets 4, 5 or 6", lambda m: "1" not in m and bool({"4", "5", "6"} & m), "C1", 4),
              ("none of 1, 4-7", lambda m: not ({"1", "4", "5", "6", "7"} & m), "0.8", 1))
    for label, sel, col, z in groups:
        pts = np.array([r["critical_speeds"][:2] for r in valid if sel(met_of(r))]).reshape(-1, 2)
        if len(pts):
            ax1.scatter(pts[:, 0], pts[:, 1], s=4 if z == 1 else 9, c=col, zorder=z,
                        label=f"{label} ({len(pts)})")
    ax1.set_xlabel("first forward critical speed ω₁ (no contact), rad/s")
    ax1.set_ylabel("second forward critical speed ω₂, rad/s")
    ax1.legend(fontsize=7, frameon=False)
    ax1.set_title("Claims met against the modal picture", fontsize=9)
    on = [(r["critical_speeds"][0], onset_of(r), "1" in met_of(r)) for r in valid]
    on = [t for t in on if t[1] is not None]
    if on:
        a = np.array(on, dtype=float)
        ax2.scatter(a[:, 0], a[:, 1], s=5, c=np.where(a[:, 2] > 0, "C0", "0.6"))
    xs = np.linspace(100, 450, 2)
    for k, ls in ((2.0, "--"), (2.5, ":")):
        ax2.plot(xs, k * xs, "k" + ls, lw=0.8, label=f"Ω = {k:g} ω₁")
    ax2.axhline(440, color="0.5", lw=0.8)
    ax2.set_xlabel("ω₁, rad/s")
    ax2.set_ylabel("first non-1T speed on the run-up, rad/s")
    ax2.legend(fontsize=7, frameon=False)
    ax2.set_title("2T onset against ω₁ (blue: claim 1 met)", fontsize=9)
    return str(plots.save(fig, Path(path)))


def onset_of(rec: dict) -> float | None:
    """First non-1T speed of a stored record (from its label line)."""
    tab = {}
    for item in rec["labels"].split():
        s, lab = item.split(":")
        c, t = lab.split("/")
        tab[float(s)] = {"c": c, "t": t}
    return onset(tab)
