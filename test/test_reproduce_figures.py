"""The paper-layout bifurcation figures of ``reproduce``: panels, axes ranges, labels, and
the 'paper says / we get' table computed from the sweep (tiny grid, few revolutions)."""
import numpy as np
import pytest

from rotor_rub_sim.studies import reproduce as rp
from rotor_rub_sim.studies.sweep import Axis, SweepDefinition, run_sweep

SPEEDS = (430.0, 445.0, 470.0, 560.0, 740.0)


@pytest.fixture(scope="module")
def result():
    cases = {k: ov for k, _, _, ov, _ in rp.STUDIES if k in ("table1", "xi180")}
    d = SweepDefinition(speeds=SPEEDS, axes=(Axis.cases("study", cases),), mode="runup",
                        settle=20, settle_carry=10, revolutions=16)
    return run_sweep(d, workers=1, progress=False)


def _panels(fig):
    plots = [ax for ax in fig.axes if ax.axison]
    text = [ax for ax in fig.axes if not ax.axison]
    return plots, text


def test_figure_has_both_discs_on_the_papers_axes(result):
    ylim = rp.bifurcation_ylim(result)
    fig = rp.paper_bifurcation_figure(result, "table1", 0, ylim)
    plots, text = _panels(fig)
    assert len(plots) == 2 and len(text) == 1
    for ax, disc, tag in zip(plots, ("compressor", "turbine"), ("(a)", "(b)")):
        assert ax.get_title().startswith(f"{tag} {disc} disc") and "runup" in ax.get_title()
        assert ax.get_xlim() == pytest.approx(rp.PAPER_SPEED_RANGE)
        assert ax.get_ylim() == pytest.approx(tuple(v * 1e6 for v in ylim[disc]))
        assert ax.get_ylabel() == "Poincaré y (µm)"
        # one number per paper band on the panel's band strip
        nums = [t.get_text() for t in ax.texts]
        assert nums == [str(k + 1) for k in range(len(rp.PAPER_BANDS["table1"]))]
    assert plots[1].get_xlabel() == "Ω (rad/s)"
    assert fig.get_suptitle().startswith("Fig. 7: bifurcation diagrams")
    side = text[0].texts[0].get_text()
    assert "1. 200–440 rad/s. Paper:" in side and "8. 730–800 rad/s" in side


def test_common_y_range_covers_every_study_and_the_clearance(result):
    ylim = rp.bifurcation_ylim(result)
    for j, disc in enumerate(result.discs):
        y = result.data["poincare_y"][0, :, :, :, j]
        lo, hi = ylim[disc]
        assert lo < np.nanmin(y) and hi > np.nanmax(y) and lo < 2e-5 < hi
    a = rp.paper_bifurcation_figure(result, "table1", 0, ylim)
    b = rp.paper_bifurcation_figure(result, "xi180", 0, ylim)
    assert [ax.get_ylim() for ax in _panels(a)[0]] == [ax.get_ylim() for ax in _panels(b)[0]]


def test_band_table_is_computed_from_the_sweep_labels(result):
    rows = rp.band_rows(result, "table1")
    assert [(r["lo"], r["hi"]) for r in rows] == [(b.lo, b.hi) for b in rp.PAPER_BANDS["table1"]]
    by_lo = {r["lo"]: r for r in rows}
    assert by_lo[200]["speeds"] == [430.0] and by_lo[440]["speeds"] == [445.0]
    assert by_lo[730]["speeds"] == [740.0] and by_lo[480]["speeds"] == []
    assert by_lo[480]["discs"]["turbine"]["verdict"] == "–"
    for r in rows:
        for j, disc in enumerate(result.discs):
            got = [str(result.data["label"][0, 0, 0, list(SPEEDS).index(s), j])
                   for s in r["speeds"]]
            cell = r["discs"][disc]
            assert sum(cell["labels"].values()) == pytest.approx(1.0 if got else 0.0)
            if got:
                assert cell["labels"][got[0]] == pytest.approx(got.count(got[0]) / len(got))
    # relabel the sweep: the table follows
    fake = result.data["label"].copy()
    k = list(SPEEDS).index(740.0)
    result.data["label"][0, 0, 0, k, :] = "4T"
    try:
        cell = {r["lo"]: r for r in rp.band_rows(result, "table1")}[730]["discs"]["compressor"]
        assert cell["text"] == "4T 100 %" and cell["verdict"] == "agrees"
        result.data["label"][0, 0, 0, k, :] = "QP"
        cell = {r["lo"]: r for r in rp.band_rows(result, "table1")}[730]["discs"]["compressor"]
        assert cell["text"] == "QP 100 %" and cell["verdict"] == "no"
        side = rp.paper_bifurcation_figure(result, "table1").axes[-1].texts[0].get_text()
        assert "compressor QP 100 % (no)" in side
    finally:
        result.data["label"][:] = fake
    md = "\n".join(rp.band_table(rows))
    assert md.startswith("| band (rad/s) | paper says | compressor: we get (runup) |")
    assert md.count("\n") == len(rows) + 1


def test_paper_bands_allow_labels_as_described():
    b = rp.PaperBand(0, 1, "", ("nT", "QP"))
    assert b.allows("1T") and b.allows("7T") and b.allows("QP") and not b.allows("chaos")
    r = rp.PaperBand(0, 1, "", ("non-1T",))
    assert r.allows("2T") and r.allows("chaos") and not r.allows("1T") \
        and not r.allows("unknown")
    last = rp.PAPER_BANDS["table1"][-1]
    assert last.contains(800.0) and not rp.PAPER_BANDS["table1"][0].contains(440.0)
    for key, *_ in rp.STUDIES:
        bands = rp.PAPER_BANDS[key]
        assert bands[0].lo == rp.PAPER_SPEED_RANGE[0] and bands[-1].hi == rp.PAPER_SPEED_RANGE[1]
        assert all(a.hi == b.lo for a, b in zip(bands, bands[1:]))


def test_a_finished_sweep_of_the_same_plan_is_reused(result, tmp_path):
    path = result.save(tmp_path / "sweep.npz")
    d, p = result.definition, result.meta["params"]
    again = rp.finished_sweep(path, d, p)
    assert again is not None and again.meta["key"] == result.meta["key"]
    other = SweepDefinition(speeds=d.speeds, axes=d.axes, mode=d.mode, settle=d.settle,
                            settle_carry=d.settle_carry, revolutions=d.revolutions + 1)
    assert rp.finished_sweep(path, other, p) is None
    assert rp.finished_sweep(tmp_path / "none.npz", d, p) is None
