"""Results that travel: pandas with units in attrs, polars, xarray with units and time as the
coordinate, python-control's TimeResponseData, a clear error naming the pip package when one
is missing, and a folder of result files queried as one table with DuckDB."""

import sys

import duckdb
import numpy as np
import pytest

import servohex as sx


@pytest.fixture(scope="module")
def runs():
    cfg = sx.load("hahn-map")
    circle = sx.signals.circle(home=cfg)
    return {c: sx.simulate(cfg, controller=c, signal=circle, t_end=0.5) for c in ("PD", "FL-RMNP")}


def test_pandas_frame_carries_units_and_labels(runs):
    r = runs["PD"]
    df = r.to_pandas()
    assert df.index.name == "t" and len(df) == len(r.t) == 501
    np.testing.assert_array_equal(df["p_ii_4"].to_numpy(), r.p_ii[:, 4])
    units = df.attrs["units"]
    assert (units["t"], units["pose_x"], units["pose_phi"], units["velocity_z"], units["acceleration_psi"]) == ("s", "m", "rad", "m/s", "rad/s^2")
    assert (units["u_0"], units["p_i_0"], units["force_5"], units["supply_flow_2"]) == ("V", "Pa", "N", "kg/s")
    assert (df.attrs["controller"], df.attrs["plant"], df.attrs["signal"], df.attrs["preset"]) == ("PD", "NMNPLV", "circle", "hahn-map")
    assert set(units) == {"t", *df.columns}


def test_polars_frame_has_the_columns_and_labels(runs):
    r = runs["FL-RMNP"]
    df = r.to_polars()
    assert df.columns[0] == "t" and df.height == len(r.t)
    np.testing.assert_array_equal(df["pose_ref_y"].to_numpy(), r.pose_ref[:, 1])
    assert df["controller"].unique().to_list() == ["FL-RMNP"] and df["signal"].unique().to_list() == ["circle"]
    assert set(df.columns) == set(r.units()) | set(sx.result.LABELS)


def test_xarray_dataset_has_time_as_coordinate_and_units(runs):
    r = runs["PD"]
    ds = r.to_xarray()
    assert ds["t"].attrs["units"] == "s" and list(ds["dof"].values) == list(sx.result.DOF)
    np.testing.assert_array_equal(ds["t"].values, r.t)
    np.testing.assert_array_equal(ds["pose"].sel(dof="z").values, r.pose[:, 2])
    np.testing.assert_array_equal(ds["p_i"].sel(leg=3).values, r.p_i[:, 3])
    assert ds["p_i"].attrs["units"] == "Pa" and ds["u"].attrs["units"] == "V" and ds["supply_flow"].attrs["units"] == "kg/s"
    assert ds["acceleration"].attrs["dof_units"] == ["m/s^2"] * 3 + ["rad/s^2"] * 3
    assert ds.attrs["controller"] == "PD" and ds.attrs["command_unit"] == "V"
    # time as the coordinate: a value picked by time is the sample at that time
    assert float(ds["pose"].sel(t=0.25, dof="x")) == r.pose[250, 0]


def test_control_time_response_has_reference_in_and_pose_out(runs):
    import control

    r = runs["FL-RMNP"]
    resp = r.to_control()
    assert isinstance(resp, control.TimeResponseData)
    assert resp.output_labels == list(sx.result.DOF) and resp.input_labels[0] == "x_ref"
    np.testing.assert_array_equal(resp.time, r.t)
    np.testing.assert_array_equal(resp.outputs[2], r.pose[:, 2])
    np.testing.assert_array_equal(resp.inputs[5], r.pose_ref[:, 5])


@pytest.mark.parametrize(("method", "module"), [("to_pandas", "pandas"), ("to_polars", "polars"), ("to_xarray", "xarray"), ("to_control", "control")])
def test_a_missing_package_is_a_clear_error(runs, monkeypatch, method, module):
    monkeypatch.setitem(sys.modules, module, None)  # import fails as if not installed
    with pytest.raises(ImportError, match=rf"Result.{method} needs {module}: pip install {module}"):
        getattr(runs["PD"], method)()


def test_a_folder_of_results_is_one_table_for_duckdb(runs, tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    for name, r in runs.items():
        r.save(folder / f"circle__{name}.parquet")
    rows = duckdb.sql(
        f"SELECT controller, plant, signal, preset, count(*) AS n, max(abs(pose_x - pose_ref_x)) AS worst "
        f"FROM read_parquet('{folder}/*.parquet') GROUP BY ALL ORDER BY controller"
    ).fetchall()
    worst = {c: float(np.abs(r.pose[:, 0] - r.pose_ref[:, 0]).max()) for c, r in runs.items()}
    assert rows == [(c, "NMNPLV", "circle", "hahn-map", 501, worst[c]) for c in ("FL-RMNP", "PD")]
    assert worst["PD"] > 3 * worst["FL-RMNP"]


def test_report_writes_the_html_of_the_run(runs, tmp_path):
    pytest.importorskip("plotly")
    path = runs["FL-RMNP"].report(tmp_path / "run.html")
    assert path == tmp_path / "run.html" and path.stat().st_size > 10_000
    assert "FL-RMNP" in path.read_text(encoding="utf-8")
