"""Claim-by-claim verdicts (match / partial / no) of a verified parameter set: claims 1–7 on
its fine run-up, claims 8–10 on the paper's parameter studies (docs/calibration.md)."""
from __future__ import annotations

import numpy as np

from rotor_rub_sim.studies.calibration.scoring import HIGH_PERIOD, _near, onset


def _frac(tab, lo, hi, ok, both=True) -> float:
    sel = [s for s in tab if lo <= s <= hi]
    if not sel:
        return float("nan")
    good = [(tab[s]["c"] in ok and tab[s]["t"] in ok) if both else
            (tab[s]["c"] in ok or tab[s]["t"] in ok) for s in sel]
    return float(np.mean(good))


def _bands(tab, disc) -> str:
    out = []
    for s in sorted(tab):
        lab = tab[s][disc]
        if out and out[-1][2] == lab:
            out[-1][1] = s
        else:
            out.append([s, s, lab])
    return "; ".join(f"{a:g}" + ("" if a == b else f"–{b:g}") + f" {lab}" for a, b, lab in out)


def _agreement(a: dict, b: dict) -> float:
    common = [s for s in a if s in b]
    return float(np.mean([(a[s]["c"] == b[s]["c"]) and (a[s]["t"] == b[s]["t"]) for s in common]))


def _amp(tab, disc, lo=200.0, hi=800.0) -> float:
    """Largest y (m) of a disc over the speed range (the top of its bifurcation diagram)."""
    return max(r["ymax_" + disc] for s, r in tab.items() if lo <= s <= hi)


def _window(tab, lo, hi, lab="1T") -> list:
    return [s for s in sorted(tab) if lo < s < hi and tab[s]["c"] == lab and tab[s]["t"] == lab]


def verdicts(main: dict, studies: dict) -> list:
    """Claim-by-claim: the paper's statement, ours (numbers), match / partial / no."""
    out = []
    t = main
    on = onset(t)
    below = all(t[s]["c"] == "1T" and t[s]["t"] == "1T" for s in t if s < (on or 1e9))
    after = [s for s in sorted(t) if on is not None and on <= s <= on + 20]
    both2 = [s for s in after if t[s]["c"] == "2T" and t[s]["t"] == "2T"]
    v = "no"
    if on is not None and below:
        if abs(on - 440) <= 15 and both2:
            v = "match"
        elif abs(on - 440) <= 40:
            v = "partial"
    out.append({"claim": 1, "paper": "1T below ~450 rad/s; jump near 440 rad/s, both discs 2T",
                "ours": f"1T on both discs up to {on - 5 if on else 800:g} rad/s; first non-1T at "
                        f"{on} rad/s ({t[on]['c']}/{t[on]['t']} compressor/turbine)" if on else
                        "1T everywhere", "verdict": v})
    r = _near(t, 250)
    v = "match" if r["Ft"] == 0 and abs(r["Fc"] - 28) <= 6 else \
        ("partial" if r["Ft"] == 0 and 14 <= r["Fc"] <= 42 else "no")
    out.append({"claim": 2, "paper": "250 rad/s: only the compressor disc rubs, peak ≈ 28 N",
                "ours": f"compressor peak {r['Fc']:.1f} N, turbine {r['Ft']:.1f} N "
                        f"({r['c']}/{r['t']})", "verdict": v})
    f = _frac(t, 450, 480, ("2T", "QP"))
    w = _window(t, 480, 550)
    v = "match" if f >= 0.75 and w else ("partial" if f > 0 or w else "no")
    out.append({"claim": 3, "paper": "450–480 rad/s 2T or QP; then 1T again",
                "ours": f"{100 * f:.0f} % of 450–480 rad/s 2T/QP on both discs; 1T again at "
                        f"{w[0]:g}–{w[-1]:g} rad/s" if w else
                        f"{100 * f:.0f} % of 450–480 rad/s 2T/QP; no 1T window in 480–550",
                "verdict": v})
    fq = _frac(t, 550, 610, ("QP",))
    fa = _frac(t, 550, 610, ("QP",) + HIGH_PERIOD + ("3T", "4T"), both=False)
    v = "match" if fq >= 0.6 else ("partial" if fq > 0 or fa >= 0.3 else "no")
    out.append({"claim": 4, "paper": "550–610 rad/s quasi-periodic (closed curve)",
                "ours": f"QP on both discs at {100 * fq:.0f} % of 550–610 rad/s; non-1T/2T "
                        f"(QP, 3T+, chaos) on either disc at {100 * fa:.0f} %", "verdict": v})
    r = _near(t, 650)
    w = _window(t, 610, 650)
    ok650 = r["c"] == "2T" and r["t"] == "2T"
    v = "match" if ok650 and w else ("partial" if ok650 or (r["c"] == "2T" or r["t"] == "2T")
                                      else "no")
    out.append({"claim": 5, "paper": "650 rad/s 2T, after the QP and 1T windows",
                "ours": f"650 rad/s: {r['c']}/{r['t']}; 1T window in 610–650: "
                        + (f"{w[0]:g}–{w[-1]:g}" if w else "none"), "verdict": v})
    f4 = _frac(t, 730, 800, ("4T",))
    f4a = _frac(t, 730, 800, ("4T",), both=False)
    v = "match" if f4 >= 0.6 else ("partial" if f4a > 0 else "no")
    out.append({"claim": 6, "paper": "from ~730 rad/s 4T",
                "ours": f"4T on both discs at {100 * f4:.0f} % of 730–800 rad/s (either disc "
                        f"{100 * f4a:.0f} %); bands " + _bands({s: t[s] for s in t if s >= 700},
                                                              "c"), "verdict": v})
    n_ok, parts = 0, []
    for s, want in ((470, "t"), (550, "t"), (650, "t"), (730, "c"), (800, "c")):
        r = _near(t, s)
        ok = (r["Ft"] > r["Fc"] > 0) if want == "t" else (r["Fc"] > r["Ft"] > 0)
        n_ok += ok
        parts.append(f"{s}: {r['Fc']:.0f}/{r['Ft']:.0f} N {'✓' if ok else '✗'}")
    v = "match" if n_ok == 5 else ("partial" if n_ok >= 3 else "no")
    out.append({"claim": 7, "paper": "470/550/650: both rub, turbine stronger; 730/800: "
                                     "compressor stronger",
                "ours": "peak compressor/turbine " + "; ".join(parts), "verdict": v})
    if studies:
        out += _study_verdicts(main, studies)
    return out


def _study_verdicts(main: dict, st: dict) -> list:
    out = []
    base = st.get("table1", main)
    on0 = onset(base)
    a0 = _amp(base, "c")
    if "xi90" in st and "xi180" in st:
        t9, t18 = st["xi90"], st["xi180"]
        on9 = onset(t9)
        a9, a18 = _amp(t9, "c"), _amp(t18, "c")
        chaos9 = [s for s in t9 if "chaos" in (t9[s]["c"], t9[s]["t"])]
        ok9 = on9 is not None and on0 is not None and abs(on9 - on0) <= 30 and a9 < a0
        v = "match" if ok9 and not chaos9 else ("partial" if (a9 < a0) else "no")
        out.append({"claim": "8a", "paper": "ξ = 90°: jump speed moves slightly, amplitude falls; "
                                            "periodic or QP over 200–800",
                    "ours": f"first non-1T {on9} (ξ=0: {on0}) rad/s; compressor max y "
                            f"{a9 * 1e6:.1f} µm (ξ=0: {a0 * 1e6:.1f}); chaos at "
                            f"{len(chaos9)} speeds; compressor bands {_bands(t9, 'c')}",
                    "verdict": v})
        f1 = _frac(t18, 670, 800, ("1T",))
        smaller = a18 < a0 and a18 < a9
        v = "match" if smaller and f1 >= 0.9 else ("partial" if smaller or f1 >= 0.5 else "no")
        out.append({"claim": "8b", "paper": "ξ = 180°: smaller still; stable 1T over 670–800",
                    "ours": f"compressor max y {a18 * 1e6:.1f} µm (ξ=90: {a9 * 1e6:.1f}); 1T on "
                            f"both discs at {100 * f1:.0f} % of 670–800; bands "
                            f"{_bands(t18, 'c')}", "verdict": v})
    if "Rt1" in st:
        t = st["Rt1"]
        on = onset(t)
        qp = [s for s in t if "QP" in (t[s]["c"], t[s]["t"])]
        qp_in = [s for s in qp if 545 <= s <= 575]
        f1 = _frac(t, 650, 800, ("1T",))
        score9 = (on is not None and abs(on - 420) <= 15) + (bool(qp_in) and len(qp_in) == len(qp)) \
            + (f1 >= 0.8)
        out.append({"claim": "9a", "paper": "R_t1 = 1.27e-5 m: jump near 420, QP only 545–575, "
                                            "1T at high speed",
                    "ours": f"first non-1T {on} rad/s; QP at {len(qp)} speeds ({len(qp_in)} in "
                            f"545–575); 1T at {100 * f1:.0f} % of 650–800; bands {_bands(t, 'c')}",
                    "verdict": "match" if score9 == 3 else ("partial" if score9 else "no")})
    if "Rt2" in st:
        t = st["Rt2"]
        on = onset(t)
        ag = _agreement(t, base)
        ok = (on is not None and abs(on - 440) <= 15) + (ag >= 0.8)
        out.append({"claim": "9b", "paper": "R_t2 = 1.27e-5 m: jump near 440, little change",
                    "ours": f"first non-1T {on} rad/s; labels equal to ξ=0 at {100 * ag:.0f} % "
                            "of the speeds",
                    "verdict": "match" if ok == 2 else ("partial" if ok else "no")})
    if "dt1" in st:
        t = st["dt1"]
        on = onset(t, lo=350.0)
        rich = [s for s in t if 280 <= s <= 330 and (t[s]["c"], t[s]["t"]) != ("1T", "1T")]
        rich0 = [s for s in base if 280 <= s <= 330 and (base[s]["c"], base[s]["t"]) != ("1T", "1T")]
        f12 = _frac(t, 200, 800, ("1T", "2T"))
        nqp = sum("QP" in (t[s]["c"], t[s]["t"]) for s in t)
        nqp0 = sum("QP" in (base[s]["c"], base[s]["t"]) for s in base)
        jump_amp = t[on]["ymax_c"] if on else float("nan")
        jump_amp0 = base[on0]["ymax_c"] if on0 else float("nan")
        items = [len(rich) > len(rich0), on is not None and abs(on - 420) <= 15,
                 jump_amp < jump_amp0, f12 >= 0.8, nqp < nqp0 or nqp0 == 0]
        out.append({"claim": "10a", "paper": "δ_t1 = 0.03 mm: richer at 280–330, jump near 420 "
                                             "with smaller amplitude, mainly 1T/2T, shorter QP",
                    "ours": f"non-1T at {len(rich)} speeds in 280–330 (ξ=0: {len(rich0)}); first "
                            f"non-1T above 350: {on} rad/s, compressor y_max there "
                            f"{jump_amp * 1e6:.1f} µm (ξ=0 at {on0}: {jump_amp0 * 1e6:.1f}); 1T/2T "
                            f"at {100 * f12:.0f} %; QP at {nqp} speeds (ξ=0: {nqp0})",
                    "items": [bool(i) for i in items],
                    "verdict": "match" if all(items) else ("partial" if sum(items) >= 2 else "no")})
    if "dt2" in st:
        t = st["dt2"]
        ag = _agreement(t, base)
        da = _amp(t, "c") / a0 - 1
        on = onset(t)
        ok = (ag >= 0.8) + (abs(da) < 0.2) + (on is not None and on0 is not None
                                              and abs(on - on0) <= 20)
        out.append({"claim": "10b", "paper": "δ_t2 = 0.03 mm: little change",
                    "ours": f"labels equal to ξ=0 at {100 * ag:.0f} % of the speeds; compressor "
                            f"max y {100 * da:+.0f} %; first non-1T {on} (ξ=0: {on0}) rad/s",
                    "verdict": "match" if ok == 3 else ("partial" if ok else "no")})
    return out

