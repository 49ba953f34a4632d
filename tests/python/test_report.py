"""The HTML report (servohex.report): one offline file whose frames and plots are the run's
samples, several runs side by side, and clear errors for input it cannot show."""

import dataclasses
import json
import re

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import servohex as sx
from servohex import report
from servohex.cli import main
from servohex.report import quality_table, scene, timeplots


@pytest.fixture(scope="module")
def pd_run():
    # 2501 samples: more than the frames (400) and the points per line (2000) of one run
    return sx.simulate("hahn-map", controller="PD", signal=sx.signals.circle(), t_end=2.5)


@pytest.fixture(scope="module")
def ms_run():
    return sx.simulate("hahn-map", controller="MS", signal=sx.signals.circle(), t_end=1.0)


def page_data(text):
    """The JSON the page's script reads."""
    match = re.search(r'<script type="application/json" id="servohex-data">(.*?)</script>', text, re.DOTALL)
    assert match, "the page holds no data element"
    return json.loads(match.group(1))


def trace(figure, name):
    """The first trace called ``name`` (for a leg: its chamber-I pressure)."""
    return next(t for t in figure["data"] if t.get("name") == name)


def test_the_report_is_one_file_that_needs_no_network(pd_run, tmp_path):
    path = report.write(pd_run, tmp_path / "report.html")
    assert path == tmp_path / "report.html"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]  # no side files, no temporaries
    text = path.read_text(encoding="utf-8")
    assert "plotly.js v" in text[:20000]  # the library is in the page
    # the markup, scripts emptied: every script inline, no stylesheet, image or frame from elsewhere
    markup = re.sub(r"(<script[^>]*>).*?</script>", r"\1</script>", text, flags=re.DOTALL | re.IGNORECASE)
    assert len(markup) < 20000
    assert markup.count("<script") == 3  # plotly.js, the data, the report's script
    assert not re.search(r"<script[^>]*\bsrc\s*=", markup, re.IGNORECASE)
    assert not re.search(r"<(link|img|iframe|object|embed)\b", markup, re.IGNORECASE)
    assert not re.search(r"https?:|//", markup.replace("<!DOCTYPE html>", ""), re.IGNORECASE)


def test_frames_are_the_recorded_samples_and_place_the_table_joints(pd_run, tmp_path):
    data = page_data(report.write(pd_run, tmp_path / "r.html").read_text(encoding="utf-8"))
    (run,) = data["runs"]
    frames = run["frames"]
    samples = scene.frame_samples(len(pd_run.t), report.MAX_FRAMES)
    assert len(samples) == report.MAX_FRAMES and samples[0] == 0 and samples[-1] == len(pd_run.t) - 1
    np.testing.assert_array_equal(frames["t"], pd_run.t[samples])
    assert data["t_end"] == pd_run.t[-1] == 2.5
    # S_i = r + A_RL0 a_i with A_RL0 = Rx(phi) Ry(theta) Rz(psi), written out here
    a = np.asarray(sx.Platform(pd_run.config).geometry()["table_joints"])
    joints = np.asarray(frames["joints"]).reshape(len(samples), -1, 3)
    for j in (0, 150, 399):
        x, y, z, phi, theta, psi = pd_run.pose[samples[j]]
        c, s = np.cos, np.sin
        rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
        ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
        rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
        expected = np.array([x, y, z]) + a @ (rx @ ry @ rz).T
        np.testing.assert_allclose(joints[j], expected * 1e3, atol=1e-3)  # mm
    assert abs(joints[399, 0, 0] - joints[0, 0, 0]) > 20  # the circle moves the table by mm, not µm
    np.testing.assert_allclose(frames["force"], pd_run.force[samples] * 1e-3, atol=1e-3 * np.max(np.abs(pd_run.force)) * 1e-3)
    np.testing.assert_allclose(frames["dp"], (pd_run.p_i - pd_run.p_ii)[samples] * 1e-5, rtol=0, atol=1e-3 * 1e-5 * np.max(np.abs(pd_run.p_i - pd_run.p_ii)))


def test_time_plots_keep_every_peak_of_the_samples(pd_run):
    figure = timeplots.figure(pd_run, report.MAX_POINTS)
    error = trace(figure, "e x")
    x = np.asarray(error["x"])
    assert 1000 < len(x) <= report.MAX_POINTS < len(pd_run.t)
    assert x[0] == 0.0 and x[-1] == 2.5
    assert np.all(np.isin(np.round(x, 7), np.round(pd_run.t, 7)))  # recorded sample times only
    peak = np.max(np.abs(pd_run.pose_error[:, 0])) * 1e3
    assert np.max(np.abs(error["y"])) == pytest.approx(peak, rel=1e-3)  # a stride would miss it
    assert figure["layout"]["xaxis"]["range"] == [0.0, 2.5]
    limit = trace(figure, "limit")
    assert limit["y"] == [5.0, 5.0]  # hahn-map: pneumatic.valve.command_max, V
    pressure = np.asarray(trace(figure, "leg 1")["y"])
    assert pressure.min() > 1.013 and pressure.max() < 7.0  # bar, between exhaust and supply


def test_min_max_decimation_keeps_the_extremes_and_the_ends():
    t = np.linspace(0.0, 10.0, 10_001)
    y = np.sin(t)
    y[1234], y[7777] = 5.0, -4.0
    x, v = timeplots.decimated(t, y, 600)
    assert len(x) <= 600 and x[0] == 0.0 and x[-1] == 10.0
    assert v.max() == 5.0 and v.min() == -4.0 and t[1234] in x
    assert np.all(np.diff(x) > 0)
    short = timeplots.decimated(t[:100], y[:100], 600)
    np.testing.assert_array_equal(short[0], t[:100])


def test_end_stops_and_saturated_valves_are_marked_per_frame(ms_run, tmp_path):
    t = ms_run.t
    u = ms_run.u.copy()
    u[600:, 4] = -ms_run.valve_limit()
    events = [sx.EndStopEvent(float(t[100]), 2, 1), sx.EndStopEvent(float(t[103]), 2, 0)]  # 3 samples, between two frames
    marked = dataclasses.replace(ms_run, u=u, events=events)
    data = page_data(report.write(marked, tmp_path / "r.html").read_text(encoding="utf-8"))
    frames = data["runs"][0]["frames"]
    samples = scene.frame_samples(len(t), report.MAX_FRAMES)
    starts = np.concatenate(([0], samples[:-1] + 1))
    for j, (first, last) in enumerate(zip(starts, samples, strict=True)):
        assert frames["end_stop"][j] == ([2] if first <= 102 and last >= 100 else [])
        assert frames["saturated"][j] == ([4] if last >= 600 else [])
    assert any(frames["end_stop"])  # the contact lies between frames, yet it is shown
    stops = trace(data["runs"][0]["plots"], "end stop")
    assert stops["x"] == [t[100]] and stops["y"] == [5.0]
    cells = dict(zip(quality_table.HEADER, quality_table.row("MS", marked), strict=True))
    assert float(cells["valve saturated (s)"]) == pytest.approx((len(t) - 600) * 1e-3, rel=1e-3)
    assert cells["end-stop entries"] == "1"


def test_several_runs_stand_side_by_side_under_one_camera(pd_run, ms_run, tmp_path):
    text = report.write([pd_run, ms_run], tmp_path / "two.html").read_text(encoding="utf-8")
    data = page_data(text)
    assert [r["label"] for r in data["runs"]] == ["PD", "MS"]
    assert 'id="scene-0"' in text and 'id="scene-1"' in text and 'id="scene-2"' not in text
    assert [len(r["frames"]["t"]) for r in data["runs"]] == [400, 400]
    assert data["t_end"] == 2.5  # the longer run
    # one time axis for both: the 1 s run's plots and command limits also span 0 to 2.5 s
    for run in data["runs"]:
        assert run["plots"]["layout"]["xaxis"]["range"] == [0.0, 2.5]
        assert trace(run["plots"], "limit")["x"] == [0.0, 2.5]
    assert timeplots.figure(ms_run, report.MAX_POINTS)["layout"]["xaxis"]["range"] == [0.0, 1.0]  # alone: its own end
    box = data["scene"]["scene"]
    for run in data["runs"]:
        joints = np.asarray(run["frames"]["joints"]).reshape(-1, 3)
        for k, axis in enumerate(("xaxis", "yaxis", "zaxis")):
            low, high = box[axis]["range"]
            assert low < joints[:, k].min() and joints[:, k].max() < high
    # two runs share the page: fewer points per line each
    assert len(trace(data["runs"][0]["plots"], "e x")["x"]) <= report.POINTS_PER_PAGE // 2
    rows = re.findall(r"<tr><td>(PD|MS)</td><td>completed</td><td>([^<]+)</td>", text)
    assert rows == [("PD", f"{sx.quality(pd_run).q_x:.4g}"), ("MS", f"{sx.quality(ms_run).q_x:.4g}")]


def test_a_compare_folder_and_the_command_line(pd_run, ms_run, tmp_path, capsys):
    folder = tmp_path / "compare"
    (folder / "results").mkdir(parents=True)
    pd_run.save(folder / "results" / "circle__PD.parquet")
    ms_run.save(folder / "results" / "circle__MS.parquet")
    (folder / "quality.csv").write_text("not a result\n")
    assert main(["report", str(folder), "--out", str(tmp_path / "out" / "report.html")]) == 0
    assert "wrote" in capsys.readouterr().out
    data = page_data((tmp_path / "out" / "report.html").read_text(encoding="utf-8"))
    assert [r["label"] for r in data["runs"]] == ["MS", "PD"]  # by file name
    assert main(["report", str(tmp_path / "missing.parquet"), "--out", str(tmp_path / "x.html")]) == 1
    assert f"{tmp_path / 'missing.parquet'}: No such file or directory" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_a_label_with_markup_stays_text_and_the_data_valid_json(ms_run, tmp_path, monkeypatch):
    # a run name that would end the data element or open a comment in it if written as it is
    label = "PD <!-- x </script><script>alert(1)</script> & <b>"
    monkeypatch.setattr(report, "labels", lambda runs: [label] * len(runs))
    text = report.write(ms_run, tmp_path / "r.html").read_text(encoding="utf-8")
    data = page_data(text)  # the element ends at its own </script>, and holds plain JSON
    assert data["runs"][0]["label"] == label
    element = re.search(r'<script type="application/json" id="servohex-data">(.*?)</script>', text, re.DOTALL)
    assert element is not None and "<" not in element.group(1)
    assert "<h2>PD &lt;!-- x &lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt; &amp; &lt;b&gt;</h2>" in text
    assert text.count("<script") == 3 and "alert(1)</script>" not in text


def test_runs_that_cannot_be_told_apart_are_named_by_their_files(pd_run, tmp_path):
    for name in ("a", "b"):
        pd_run.save(tmp_path / f"{name}.parquet")
    data = page_data(report.write([tmp_path / "a.parquet", tmp_path / "b.parquet"], tmp_path / "r.html").read_text(encoding="utf-8"))
    assert [r["label"] for r in data["runs"]] == ["PD · a", "PD · b"]


def test_bad_input_gets_an_error_that_names_it(pd_run, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(sx.FileError, match=f"folder {re.escape(str(empty))}: holds no result files") as info:
        report.write(empty, tmp_path / "r.html")
    assert info.value.path == str(empty)

    foreign = tmp_path / "foreign.parquet"
    pq.write_table(pa.table({"a": [1.0, 2.0]}), foreign)
    with pytest.raises(sx.FileError, match=f"file {re.escape(str(foreign))}: not a servohex result file"):
        report.write(foreign, tmp_path / "r.html")

    missing = tmp_path / "missing.parquet"
    with pytest.raises(FileNotFoundError) as info:
        report.write([pd_run, missing], tmp_path / "r.html")
    assert info.value.filename == str(missing)

    longer = sx.simulate(sx.load("hahn-map").replace({"leg.stroke": 0.25}), controller="PD", signal=sx.signals.circle(), t_end=0.05)
    other = longer.save(tmp_path / "stroke.parquet")
    with pytest.raises(sx.FileError, match=f"file {re.escape(str(other))}: its platform .* differs from that of results\\[0\\] .* in stroke"):
        report.write([pd_run, other], tmp_path / "r.html")
    heavier = sx.simulate(sx.load("hahn-map").replace({"payload.mass": 30.0}), controller="PD", signal=sx.signals.circle(), t_end=0.05)
    assert report.write([pd_run, heavier], tmp_path / "r.html").exists()  # same platform, another load: fine

    with pytest.raises(sx.ArgumentError, match="results holds 9 runs; a report shows at most 8"):
        report.write([pd_run] * 9, tmp_path / "r.html")
    with pytest.raises(sx.ArgumentError, match="results is empty"):
        report.write([], tmp_path / "r.html")
    with pytest.raises(TypeError, match="got int"):
        report.write([pd_run, 3], tmp_path / "r.html")
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".html") == ["r.html"]  # only the good write


@pytest.mark.parametrize(("controller", "unit", "limit"), [("RATE", "mA", 15.0), ("FORCE", "mm", 0.5)])
def test_hydraulic_commands_are_shown_against_their_valve_limit(controller, unit, limit):
    # nanua-hydraulic: the servovalve's rated current 15 mA (RATE), the proportional valve's spool_max 0.5 mm (FORCE)
    result = sx.simulate("nanua-hydraulic", controller=controller, signal=sx.signals.circle(), t_end=0.05)
    figure = timeplots.figure(result, report.MAX_POINTS)
    assert trace(figure, "limit")["y"] == [limit, limit]
    assert figure["layout"]["yaxis6"]["title"]["text"] == f"valve command ({unit})"
    pressure = np.asarray(trace(figure, "leg 1")["y"])  # chamber I, bar: oil, far above air's 7 bar
    assert pressure.max() > 20.0
