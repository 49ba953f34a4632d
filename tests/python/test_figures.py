"""Figures that answer the question: each run's errors on its own scale, DOFs at rest said to
be at rest, round-off written as "< 1e-9 m", equal ranges in the spatial panels, the sweep
against frequency from sx.frequency_response, and the run figure with errors, valve commands
and pressures."""

import dataclasses
import warnings

import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.text import Text

import servohex as sx
from servohex import figures

CFG = sx.load("hahn-map")


@pytest.fixture(scope="module")
def circles():
    circle = sx.signals.circle(home=CFG)
    return {c: sx.simulate(CFG, controller=c, signal=circle, t_end=2.5) for c in ("PD", "FL-RMNP")}  # approach, then the circle


def texts(ax):
    return [t.get_text() for t in ax.texts]


def panel(fig, r, c, what="panel"):
    """The artists of the grid panel in row r, column c (its tick labels: what="ticks")."""
    return [a for a in fig.axes[c].get_children() if a.get_gid() == f"{what} {r} {c}"]


def words(artists):
    return [a.get_text() for a in artists if isinstance(a, Text)]


def curves(artists):
    return [a for a in artists if isinstance(a, Line2D)]


def read_back(fig, r, c):
    """The panel's first line in the units of its tick labels: the labels' positions give the
    scale that maps the drawn band back to values."""
    ticks = panel(fig, r, c, "ticks")
    assert len(ticks) >= 2 and not any("e" in t.get_text() for t in ticks)
    value = [float(t.get_text().replace("\u2212", "-")) for t in ticks]
    at = [t.get_position()[1] for t in ticks]
    slope = (value[-1] - value[0]) / (at[-1] - at[0])
    return value[0] + slope * (curves(panel(fig, r, c))[0].get_ydata() - at[0])


def test_errors_have_a_scale_per_run_and_say_what_is_at_rest(circles):
    fig = figures.tracking(circles, errors=True)
    assert len(fig.axes) == 2  # one column per run, its 12 panels stacked
    circle = circles["PD"]
    moving = [k for k in range(6) if np.ptp(circle.pose_ref[:, k]) > 1e-6]
    assert moving == [0, 1]  # the circle lies in the x-y plane
    for r in range(12):
        assert words(panel(fig, r, 0, "label"))[0].endswith("\nat rest") == (r % 6 not in moving), r
    # x: PD's error is several times FL-RMNP's, and each column is scaled to its own: each
    # error fills its panel, and its tick labels read it back in mm
    pd_error = np.abs(circles["PD"].pose_error[:, 0]).max() * 1e3
    fl_error = np.abs(circles["FL-RMNP"].pose_error[:, 0]).max() * 1e3
    assert pd_error > 3 * fl_error
    for c, (name, largest) in enumerate((("PD", pd_error), ("FL-RMNP", fl_error))):
        drawn = curves(panel(fig, 0, c))[0].get_ydata()
        assert np.ptp(drawn) > 0.85, name  # of the band's height 1 (5 % margins)
        assert np.abs(read_back(fig, 0, c)).max() == pytest.approx(largest, rel=1e-9), name
        assert words(panel(fig, 0, c)) == [f"max {largest:.3g} mm"]
    # the tracking figure leaves them out and says so; each row has one scale across the runs
    fig = figures.tracking(circles)
    assert [words(panel(fig, r, 0, "label"))[0] for r in range(4)] == ["x_d (mm)", "y_d (mm)", "x\u0308_d (m/s²)", "y\u0308_d (m/s²)"]
    assert "z, φ, θ, ψ at rest in the input, not shown" in fig.texts[0].get_text()
    faint = [curves(panel(fig, 0, c))[0].get_ydata() for c in (1, 2)]  # the same reference
    np.testing.assert_array_equal(faint[0], faint[1])
    assert panel(fig, 0, 1, "ticks") and not panel(fig, 0, 2, "ticks")  # labelled once
    desired = read_back(fig, 0, 0)
    np.testing.assert_allclose(desired.max(), circle.pose_ref[:, 0].max() * 1e3, rtol=1e-9)


def test_round_off_is_written_not_drawn(circles):
    run = circles["FL-RMNP"]
    # an exact tracker of z and the angles, off by round-off only
    pose = run.pose.copy()
    pose[:, 2:] = run.pose_ref[:, 2:] + 1e-14
    exact = dataclasses.replace(run, pose=pose)
    fig = figures.tracking({"exact": exact}, errors=True)
    assert words(panel(fig, 2, 0)) == ["< 1e-9 m"] and words(panel(fig, 3, 0)) == ["< 1e-9 rad"] and not curves(panel(fig, 3, 0))
    assert words(panel(fig, 0, 0))[0].startswith("max ") and curves(panel(fig, 0, 0))
    # a table held at its start pose to round-off: every DOF at rest, said so, nothing drawn
    still = np.repeat(run.pose_ref[:1], len(run.t), axis=0)
    held = dataclasses.replace(run, pose_ref=still, pose=still + 1e-14, acceleration_ref=0 * still, acceleration=0 * still + 1e-12)
    fig = figures.tracking({"held": held})
    assert all(words(panel(fig, r, 0)) == ["at rest"] for r in range(12))
    assert words(panel(fig, 0, 1)) == ["< 1e-9 m"] and words(panel(fig, 4, 1)) == ["< 1e-9 rad"] and words(panel(fig, 6, 1)) == ["< 1e-9 m/s²"]
    assert not any(curves(panel(fig, r, c)) for r in range(12) for c in range(2))


def test_spatial_panels_have_three_labels_and_the_same_ranges(circles):
    fig = figures.spatial(circles)
    panels = fig.axes
    assert len(panels) == 2
    for ax in panels:
        assert ax.get_xlabel() == "x (mm)" and ax.get_ylabel() == "y (mm)" and ax.get_zlabel() == "z (mm)"
        assert ax.get_xlim() == panels[0].get_xlim() and ax.get_ylim() == panels[0].get_ylim() and ax.get_zlim() == panels[0].get_zlim()
    # the ranges cover both runs' paths
    home = np.asarray(circles["PD"].signal["home"])[:3]
    for r in circles.values():
        x = (r.pose[:, 0] - home[0]) * 1e3
        low, high = panels[0].get_xlim()
        assert low <= x.min() and x.max() <= high


def test_the_sweep_is_read_against_frequency():
    # x swept alone, 0 to 8 Hz in 2 s: x has a response, the other DOF are at rest
    sweep = sx.signals.sine_sweep(home=CFG, f_end=8.0, rate=4.0, displacement=(0.005, 0, 0, 0, 0, 0), acceleration=(5.0, 0, 0, 0, 0, 0))
    runs = {c: sx.simulate(CFG, controller=c, signal=sweep) for c in ("PD", "FL-RMNP")}
    fig = figures.frequency_responses(runs)
    assert len(fig.axes) == 6  # a column per DOF: magnitude above phase
    assert fig.axes[0].get_xscale() == "log" and fig.axes[0].get_xlabel() == "frequency (Hz)"
    assert [line.get_label() for line in curves(panel(fig, 0, 0))] == ["PD", "FL-RMNP"]
    for k in range(1, 6):
        assert words(panel(fig, 0, k)) == ["at rest"] and not curves(panel(fig, 0, k)) and not curves(panel(fig, 1, k))
    fr = sx.frequency_response(runs["PD"], threshold=0.9)
    f = curves(panel(fig, 0, 0))[0].get_xdata()
    db = read_back(fig, 0, 0)
    band = fr.band[:, 0] & (fr.frequency > 0)
    paired = np.r_[False, band[:-1]] | np.r_[band[1:], False]
    keep = (band & paired)[1:]  # coherent bins with a coherent neighbour
    np.testing.assert_allclose(f, fr.frequency[1:])
    np.testing.assert_allclose(db[keep], 20 * np.log10(fr.magnitude[1:, 0][keep]), rtol=1e-9, atol=1e-9)
    assert keep.sum() >= 3 and np.isnan(db[~keep]).all()
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["PD", "FL-RMNP"]


def test_run_figure_shows_errors_commands_and_pressures(circles, tmp_path):
    pd, fl = circles["PD"], circles["FL-RMNP"]
    fig = fl.plot(tmp_path / "pose.png", versus=pd)
    assert (tmp_path / "pose.png").stat().st_size > 50_000
    assert len(fig.axes) == 15
    errors = fig.axes[6:12]
    assert errors[0].get_yscale() == "log" and [line.get_label() for line in errors[0].lines] == ["FL-RMNP", "PD"]
    # the envelope keeps the peak: its largest value is the largest error (mm)
    assert max(errors[0].lines[1].get_ydata()) == pytest.approx(np.abs(pd.pose_error[:, 0]).max() * 1e3)
    commands, p_i, p_ii = fig.axes[12:]
    assert len(commands.lines) == 6 + 2 and commands.get_ylabel() == "valve command (V)"
    assert len(p_i.lines) == 6 and p_ii.get_ylabel() == "p_II (bar, abs.)"
    # thinned to a min/max envelope for drawing: the extremes are kept
    drawn = p_i.lines[0].get_ydata()
    assert len(drawn) <= figures.MAX_POINTS + 1 < len(fl.t)
    assert (drawn.min(), drawn.max()) == (fl.p_i[:, 0].min() * 1e-5, fl.p_i[:, 0].max() * 1e-5)
    alone = fl.plot()
    assert alone.axes[6].get_yscale() == "linear" and alone.axes[0].get_ylabel() == "x (mm)" and alone.axes[3].get_ylabel() == "phi (mrad)"


def test_saturation_time_counts_the_samples_at_the_limit(circles):
    run = circles["PD"]
    u = np.zeros_like(run.u)
    u[100:150, 2] = 5.0  # at the +-5 V of hahn-map's valves for 50 samples of 1 ms
    u[300:310, 4] = -7.0
    assert run.valve_limit() == 5.0
    assert dataclasses.replace(run, u=u).saturation_time() == pytest.approx(0.060)
    assert dataclasses.replace(run, u=u * 0.99).saturation_time() == pytest.approx(0.010)


def test_a_run_stopped_at_its_first_sample_gets_a_time_axis(circles):
    run = circles["PD"]
    first = {f: getattr(run, f)[:1] for f in ("t", "pose", "pose_ref", "acceleration", "acceleration_ref")}
    stopped = dataclasses.replace(run, **first, status="failed", error_time=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no singular limits
        fig = figures.tracking({"stopped": stopped}, errors=True)
    assert fig.axes[0].get_xlim() == (0.0, 1.0) and fig.axes[0].get_title() == "stopped\n(stopped at 0 s)"


def test_shared_rows_are_labelled_where_drawn_and_labels_stand_clear(circles):
    run = circles["FL-RMNP"]
    # every DOF at rest in the input: one run holds it to round-off, one moves by micrometres
    still = np.repeat(run.pose_ref[:1], len(run.t), axis=0)
    wobble = 2.5e-6 * np.sin(2 * np.pi * run.t)[:, None] * np.ones(6)
    held = dataclasses.replace(run, pose_ref=still, pose=still + 1e-14, acceleration_ref=0 * still, acceleration=0 * still + 1e-12)
    moving = dataclasses.replace(held, pose=still + wobble)
    fig = figures.tracking({"held": held, "moving": moving})
    assert words(panel(fig, 0, 1)) == ["< 1e-9 m"] and curves(panel(fig, 0, 2))
    assert panel(fig, 0, 2, "ticks") and not panel(fig, 0, 1, "ticks")  # labelled where it is drawn
    # sub-millimetre values: short labels with an offset text, the row label left of them
    fig = figures.tracking({"moving": moving}, errors=True)
    fig.canvas.draw()
    ticks = [t.get_window_extent() for t in panel(fig, 0, 0, "ticks")]
    assert any("e" in t.get_text() for t in panel(fig, 0, 0, "ticks"))  # the offset text
    (label,) = panel(fig, 0, 0, "label")
    assert label.get_window_extent().x1 < min(b.x0 for b in ticks)
    assert fig.axes[0].title.get_window_extent().y0 > max(b.y1 for b in ticks)
    # no finite value: said, not left blank
    broken = dataclasses.replace(moving, pose=moving.pose * np.nan)
    assert words(panel(figures.tracking({"broken": broken}, errors=True), 0, 0)) == ["no finite values"]
