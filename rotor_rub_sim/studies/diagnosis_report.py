"""Scoring and the report of the diagnosis evaluation (cases and runs:
:mod:`rotor_rub_sim.studies.diagnosis_eval`): rub detection and location, the fault-class
confusion per disc and at rotor level with the figures the diagnosis is judged on,
motion-type agreement, and the markdown of docs/diagnosis_eval.md.
"""
from __future__ import annotations

from collections import Counter, defaultdict

from rotor_rub_sim.diagnosis.engine import DISCS, DiagnosisConfig

from .diagnosis_eval import CLASSES, CONFIGS, FRESH_ROTORS, FRESH_ROTORS_ROUND10, \
    FRESH_ROTORS_ROUND11, NO_RUB_CLEARANCE, PARAMETER_SETS, \
    SETTLE_REVOLUTIONS, SPEEDS, STEADY_RMS_CHANGE

#: rotor-level class: rub if any disc rubs, else the first of these found at a disc
ROTOR_PRIORITY = ("rub", "transducer fault", "fluid-induced instability", "crack",
                  "misalignment", "unbalance")


def rotor_class(per_disc: dict) -> str:
    found = set(per_disc.values())
    return next((c for c in ROTOR_PRIORITY if c in found), "healthy")


def _rate(hits: int, total: int):
    return hits / total if total else None


def class_summary(sel: list[dict]) -> dict:
    """Fault-class confusion (truth x verdict) per disc and per rotor, and the figures:
    rub recall, false rub verdicts per non-rub class, transducer faults recognised,
    healthy false alarms, exact rub location, non-rub class identified (None: no case)."""
    disc = Counter((r["truth_class"][d], r["verdict_class"][d]) for r in sel for d in DISCS)
    rotor = Counter((rotor_class(r["truth_class"]), rotor_class(r["verdict_class"]))
                    for r in sel)
    rub_cases = [r for r in sel if rotor_class(r["truth_class"]) == "rub"]
    located = [r for r in rub_cases if {d for d in DISCS if r["verdict_class"][d] == "rub"}
               == {d for d in DISCS if r["truth_class"][d] == "rub"}]
    false_rub = {}
    for c in CLASSES:
        if c == "rub":
            continue
        n = sum(k for (t, _), k in disc.items() if t == c)
        false_rub[c] = _rate(sum(k for (t, v), k in disc.items() if t == c and v == "rub"), n)
    healthy = sum(k for (t, _), k in disc.items() if t == "healthy")
    other = [c for c in CLASSES if c not in ("rub", "healthy", "transducer fault")]
    n_other = sum(k for (t, _), k in disc.items() if t in other)
    n_td = sum(k for (t, _), k in disc.items() if t == "transducer fault")
    return {
        "disc": {f"{a} -> {b}": k for (a, b), k in sorted(disc.items())},
        "rotor": {f"{a} -> {b}": k for (a, b), k in sorted(rotor.items())},
        "figures": {
            "rub_recall": _rate(sum(1 for r in rub_cases
                                    if rotor_class(r["verdict_class"]) == "rub"),
                                len(rub_cases)),
            "false_rub_by_class": false_rub,
            "transducer_recognised": _rate(disc.get(("transducer fault", "transducer fault"),
                                                    0), n_td),
            "healthy_false_alarms": _rate(sum(k for (t, v), k in disc.items()
                                              if t == "healthy" and v != "healthy"), healthy),
            "rub_location_exact": _rate(len(located), len(rub_cases)),
            "non_rub_class_identified": _rate(sum(k for (t, v), k in disc.items()
                                                  if t in other and v == t), n_other),
        },
        "missing_classes": [c for c in CLASSES
                            if not any(t == c for (t, _), _k in disc.items())],
    }


def _steady(r: dict, disc: str) -> bool:
    """Same offline label on the revolutions before, and y RMS within 10 %."""
    return (r["offline"][disc] == r["offline_before"][disc]
            and r["rms_change"][disc] < STEADY_RMS_CHANGE)


def _location(flags) -> str:
    c, t = flags
    return {(False, False): "none", (True, False): "compressor", (False, True): "turbine",
            (True, True): "both"}[(bool(c), bool(t))]


def summarise(rows: list[dict]) -> dict:
    """Confusion tables over the cases whose disc motion stays inside the probe range."""
    out = {}
    rows = [r for r in rows if r["in_probe_range"]]
    splits = [("all", rows), ("clean", [r for r in rows if r["noise"] == 0]),
              ("noise 0.5 um", [r for r in rows if r["noise"] > 0])]
    splits += [(f"role {role}", [r for r in rows if r["role"] == role])
               for role in ("tune", "report") if any(r["role"] == role for r in rows)]
    # the report rotors apart: those run once a round since round 5 (their misses chose
    # later rounds' work) and those drawn blind in rounds 10 and 11
    if any(r["pset"] in FRESH_ROTORS for r in rows):
        groups = [("report rotors before round 10",
                   [r for r in rows if r["role"] == "report" and r["pset"] not in FRESH_ROTORS]),
                  ("fresh rotors (round 10)",
                   [r for r in rows if r["pset"] in FRESH_ROTORS_ROUND10]),
                  ("fresh rotors (round 11)",
                   [r for r in rows if r["pset"] in FRESH_ROTORS_ROUND11])]
        splits += [(name, sel) for name, sel in groups if sel]
    for name, sel in splits:
        tp = sum(1 for r in sel if any(r["truth"]) and r["suspected"])
        fn = sum(1 for r in sel if any(r["truth"]) and not r["suspected"])
        fp = sum(1 for r in sel if not any(r["truth"]) and r["suspected"])
        tn = sum(1 for r in sel if not any(r["truth"]) and not r["suspected"])
        loc = Counter((_location(r["truth"]),
                       _location([d in r["located"] for d in DISCS])) for r in sel)
        per_disc = {}
        for j, disc in enumerate(DISCS):
            ptp = sum(1 for r in sel if r["truth"][j] and disc in r["located"])
            pfn = sum(1 for r in sel if r["truth"][j] and disc not in r["located"])
            pfp = sum(1 for r in sel if not r["truth"][j] and disc in r["located"])
            ptn = sum(1 for r in sel if not r["truth"][j] and disc not in r["located"])
            warned = sum(1 for r in sel if r["truth"][j] and disc not in r["located"]
                         and r["live"][disc]["rub_possible"])
            per_disc[disc] = {"tp": ptp, "fn": pfn, "fp": pfp, "tn": ptn,
                              "missed_but_warned_lifted": warned,
                              "recall": ptp / max(ptp + pfn, 1),
                              "false_alarm_rate": pfp / max(pfp + ptn, 1)}
        motion = Counter()
        steady = agree = agree_xy = 0
        for r in sel:
            for disc in DISCS:
                if not _steady(r, disc):
                    continue
                steady += 1
                live = r["live"][disc]["label"]
                motion[(r["offline"][disc], live)] += 1
                agree += live == r["offline"][disc]
                agree_xy += live == r["offline_xy"][disc]
        out[name] = {
            "classes": class_summary(sel),
            "cases": len(sel), "detection": {"tp": tp, "fn": fn, "fp": fp, "tn": tn,
                                             "recall": tp / max(tp + fn, 1),
                                             "false_alarm_rate": fp / max(fp + tn, 1)},
            "location": {f"{a} -> {b}": k for (a, b), k in sorted(loc.items())},
            "location_exact": sum(k for (a, b), k in loc.items() if a == b) / max(len(sel), 1),
            "per_disc": per_disc,
            "motion": {f"{a} -> {b}": k for (a, b), k in sorted(motion.items())},
            "motion_steady_disc_cases": steady,
            "motion_agreement": agree / max(steady, 1),
            "motion_agreement_exact_xy": agree_xy / max(steady, 1),
        }
    return out


TARGETS = (("rub_recall", "rub recall (rotor)", ">= 95 %"),
           ("rub_location_exact", "rub location exact (of the rub cases)", ">= 95 %"),
           ("transducer_recognised", "transducer faults recognised", ">= 95 %"),
           ("healthy_false_alarms", "healthy false alarms (disc)", "0"),
           ("non_rub_class_identified", "non-rub class identified (disc)", ">= 85 %"))


def _pct(v) -> str:
    return "no case" if v is None else f"{100 * v:.1f} %"


def class_section(c: dict) -> list[str]:
    """Markdown of :func:`class_summary`: the figures, then both confusion matrices."""
    f = c["figures"]
    lines = ["Fault classes (confirmed verdicts, after persistence):", "",
             "| figure | value | target |", "|---|---|---|"]
    lines += [f"| {label} | {_pct(f[key])} | {target} |" for key, label, target in TARGETS]
    lines += [f"| false rub verdicts on {cls} (disc) | {_pct(v)} | <= 2 % |"
              for cls, v in f["false_rub_by_class"].items()]
    lines.append("")
    for title, table in (("per disc", c["disc"]), ("rotor level", c["rotor"])):
        truths = [t for t in CLASSES if any(k.startswith(t + " -> ") for k in table)]
        verdicts = [v for v in CLASSES + ("unknown",)
                    if any(k.endswith(" -> " + v) for k in table)]
        lines += [f"Confusion {title} (rows truth, columns verdict):", "",
                  "| truth \\ verdict | " + " | ".join(verdicts) + " |",
                  "|---|" + "---|" * len(verdicts)]
        for t in truths:
            cells = [str(table.get(f"{t} -> {v}", 0)) for v in verdicts]
            lines.append(f"| {t} | " + " | ".join(cells) + " |")
        lines.append("")
    if c["missing_classes"]:
        lines += ["No case of: " + ", ".join(c["missing_classes"]) + ".", ""]
    return lines


RIG_HEADER = (
    "Grid (rotor_rub_sim/studies/rig_cases.py): every rig fault and transducer effect "
    "(misalignment, crack, cross coupling past its stability onset, unbalance step, probe "
    "runout, gap drift, spikes, dropouts, a stuck probe, a probe reading zeros, a failed "
    "probe), two amplitudes each where it has one, alone (`no rub`: clearances 1 mm) and "
    "with rub (`both`: the rotor's own clearances), one speed (300, 500, 700 rad/s; cross "
    "coupling at its whirl speed) and probe noise (0, 0.5 um RMS) per case in turn "
    "(`--full`: all six); rotors {rotors}. Roles: {roles}. The engine gets a healthy "
    "baseline of the case's speed band (the same rotor and speed, clearances open, no "
    "fault, its probe runout). Ground truth per disc: a transducer effect on one of its "
    "probes = transducer fault (probe runout is the shaft's: in the baseline, not a "
    "fault); else rub where the contact flags say; else the rotor fault of the labels "
    "(core.labels.active_faults) at both discs; else healthy. Glitches and dropouts come at "
    "random instants: such an effect is a fault of the probe once it has produced an "
    "event within the engine's probe memory (5 s) before the end of the window; "
    "{unseen} case(s) had one that produced none and are scored without it. Window "
    "{window} revolutions after 150 settling revolutions, 10 kHz, 100-sample blocks; each "
    "case records two windows, or one window and three evaluation periods (the "
    "persistence filter's 1.5 s) if that is longer.")


def rig_section(rows: list[dict]) -> list[str]:
    """Per rig fault and configuration: the cases whose verdict is the truth at both
    discs, tune and report rotors apart."""
    count = defaultdict(lambda: [0, 0, 0, 0])
    for r in rows:
        if not r.get("name") or "rig_faults" not in r:
            continue
        fault = r["name"].split("/")[1].rstrip("01")
        c = count[(fault, r["config"])]
        k = 0 if r["role"] == "tune" else 2
        c[k] += 1
        c[k + 1] += r["in_probe_range"] and r["verdict_class"] == r["truth_class"]
    lines = ["## Per rig fault (cases with the true class at both discs)", "",
             "| fault | configuration | tune rotors | report rotors |", "|---|---|---|---|"]
    for (fault, config), (nt, ot, nr, orr) in sorted(count.items()):
        lines.append(f"| {fault} | {config} | {ot}/{nt} | {orr}/{nr} |")
    return lines + [""]


def markdown(summary: dict, rows: list[dict], meta: dict) -> str:
    classes = ("none", "compressor", "turbine", "both")
    if meta.get("grid") == "rig":
        roles = Counter((r["pset"], r["role"]) for r in rows)
        rotors = sorted({r["pset"] for r in rows})
        lines = ["# Diagnosis evaluation on the rig's faults", "",
                 f"Made by `{meta['command']}` ({meta['cases']} cases, {meta['wall_s']:.0f} s "
                 f"wall, {meta['workers']} processes). " + RIG_HEADER.format(
                     rotors=", ".join(rotors), window=meta["window"],
                     unseen=sum(bool(r.get("transducer_effect_unseen")) for r in rows),
                     roles="; ".join(f"{p}: {role}" for (p, role) in sorted(roles))), ""]
        lines += rig_section(rows)
        return _body(lines, summary, rows, classes, missing=False)
    lines = ["# Diagnosis evaluation", "",
             f"Made by `{meta['command']}` ({meta['cases']} cases, {meta['wall_s']:.0f} s wall, "
             f"{meta['workers']} processes). Grid: parameter sets {', '.join(PARAMETER_SETS)}; "
             f"configurations {', '.join(CONFIGS)} (no rub: both clearances "
             f"{NO_RUB_CLEARANCE * 1e3:g} mm; one point disabled for the single-disc cases); "
             f"speeds {SPEEDS[0]}..{SPEEDS[-1]} rad/s step {SPEEDS[1] - SPEEDS[0]}; probe noise "
             "0 and 0.5 um RMS (noise_floor set to it; 1 nm for the clean probes). "
             f"Window {meta['window']} revolutions "
             f"after {SETTLE_REVOLUTIONS} settling revolutions, 10 kHz, 100-sample blocks. "
             "Ground truth: the core's contact flags in the analysed window. Motion reference: "
             "the shared classifier on the core's exact Poincaré points (y, y') of each disc "
             "as the sweeps call it (scale = the disc's clearance delta and Omega delta; the y "
             "signal in the aperiodic branch); steady = the same label on the revolutions "
             "before and the y RMS within 10 % of it.", ""]
    return _body(lines, summary, rows, classes, missing=True)


def _body(lines, summary, rows, classes, missing: bool) -> str:
    for name, s in summary.items():
        det = s["detection"]
        lines += [f"## {name} ({s['cases']} cases)", "",
                  "Rub detection (rotor level):", "",
                  "| truth \\ diagnosis | rub | no rub |", "|---|---|---|",
                  f"| rub | {det['tp']} | {det['fn']} |",
                  f"| no rub | {det['fp']} | {det['tn']} |", "",
                  f"Recall **{100 * det['recall']:.1f} %**, false alarms "
                  f"**{100 * det['false_alarm_rate']:.1f} %** of the no-rub cases (rub "
                  "verdicts confirmed by the persistence filter).", ""]
        lines += class_section(s["classes"])
        lines += [
                  "Location (which discs rub; rows truth, columns diagnosis):", "",
                  "| truth \\ diagnosis | " + " | ".join(classes) + " |",
                  "|---|" + "---|" * len(classes)]
        for a in classes:
            cells = [str(s["location"].get(f"{a} -> {b}", 0)) for b in classes]
            lines.append(f"| {a} | " + " | ".join(cells) + " |")
        lines += ["", f"Exact location: {100 * s['location_exact']:.1f} % of cases. Per disc: "
                  + "; ".join(f"{d} recall {100 * v['recall']:.1f} %, false alarms "
                              f"{100 * v['false_alarm_rate']:.1f} % "
                              f"({v['missed_but_warned_lifted']}"
                              " of the missed flagged WARN 'centre lifted, may rub too')"
                              for d, v in s["per_disc"].items()) + ".", ""]
        labels = sorted({k.split(" -> ")[0] for k in s["motion"]}
                        | {k.split(" -> ")[1] for k in s["motion"]})
        lines += ["Motion type on steady disc-cases (rows offline, columns live):", "",
                  "| offline \\ live | " + " | ".join(labels) + " |",
                  "|---|" + "---|" * len(labels)]
        for a in labels:
            cells = [str(s["motion"].get(f"{a} -> {b}", 0)) for b in labels]
            lines.append(f"| {a} | " + " | ".join(cells) + " |")
        lines += ["", f"Agreement **{100 * s['motion_agreement']:.1f} %** of "
                  f"{s['motion_steady_disc_cases']} steady disc-cases with the sweeps' label "
                  "(exact y, y'); "
                  f"{100 * s['motion_agreement_exact_xy']:.1f} % with the same classification "
                  "of the exact (x, y) keyphasor points.", ""]
    outside = [r for r in rows if not r["in_probe_range"]]
    lines += ["## Cases beyond the probe range (not scored)", "",
              f"{len(outside)} cases move a disc further than the probes' "
              f"{DiagnosisConfig().max_displacement * 1e3:g} mm range (max_displacement): the "
              "samples beyond it are invalid, their long runs restart the window, and the "
              "engine reports that instead of a diagnosis (status, level WARN).", "",
              "| parameter set | configuration | speed | noise um | peak mm | status "
              "| first flag |",
              "|---|---|---|---|---|---|---|"]
    for r in outside:
        flag = r["flags"][0] if r["flags"] else ""
        lines.append(f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
                     f"{r['peak_displacement_m'] * 1e3:.2f} | {r['status']} | {flag} |")
    lines.append("")
    rows = [r for r in rows if r["in_probe_range"]]
    wrong = [r for r in rows if any(r["truth"]) != r["suspected"]
             or _location(r["truth"]) != _location([d in r["located"] for d in DISCS])]
    lines += ["## Cases with a wrong detection or location", "",
              "| parameter set | configuration | speed | noise um | contact fraction c / t | "
              "diagnosis | live 2X,3X ratio c / t | centre shift c / t |",
              "|---|---|---|---|---|---|---|---|"]
    for r in wrong:
        lc, lt = r["live"]["compressor"], r["live"]["turbine"]
        lines.append(
            f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
            f"{r['contact_fraction'][0]:.3f} / {r['contact_fraction'][1]:.3f} | "
            f"{_location([d in r['located'] for d in DISCS])}"
            f"{'' if r['location_certain'] else ' (uncertain)'} | "
            f"{lc['harmonic_ratio']:.4f} / {lt['harmonic_ratio']:.4f} | "
            f"{lc['dc_shift']:+.4f} / {lt['dc_shift']:+.4f} |")
    mism = [(r, d) for r in rows for d in DISCS
            if _steady(r, d) and r["live"][d]["label"] != r["offline"][d]]
    lines += ["", "## Steady disc-cases where the motion type differs", "",
              "| parameter set | configuration | speed | noise um | disc | offline (y, y') | "
              "exact (x, y) | live |", "|---|---|---|---|---|---|---|---|"]
    for r, d in mism:
        lines.append(f"| {r['pset']} | {r['config']} | {r['speed']} | {r['noise'] * 1e6:g} | "
                     f"{d} | {r['offline'][d]} | {r['offline_xy'][d]} | "
                     f"{r['live'][d]['label']} |")
    if not missing:
        return "\n".join(lines) + "\n"
    lines += ["", "## The rig's own faults", "",
              "This grid holds only healthy and rub cases, all on tuning rotors (the "
              "thresholds were chosen looking at them). The rig's faults and transducer "
              "effects, on twelve rotors with report-only ones: `--rig` "
              "(docs/diagnosis_rig_eval.md). New cases are data: `--cases FILE` (a JSON "
              "list of case dicts, fields in rotor_rub_sim/studies/diagnosis_eval.py).", ""]
    return "\n".join(lines) + "\n"
