"""servohex.signals.from_csv: columns by header name (a pandas index column is ignored),
units from the header converted to SI, and ambiguous or broken files refused with a
FileError naming the file, what was found and what is expected."""

import numpy as np
import pytest

import servohex as sx
import servohex.signals as signals

HOME = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
NAMES = ("t", "x", "y", "z", "phi", "theta", "psi")


def trajectory(t):
    """A smooth pose offset per DOF (m, rad) at times t (s), shape (N, 6)."""
    w = np.array([1.1, 1.3, 0.7, 0.9, 1.7, 0.5])
    amp = np.array([0.01, 0.02, 0.005, 0.01, 0.02, 0.03])
    return amp * np.sin(np.outer(t, w))


def write_like_pandas(path, columns):
    """What ``pandas.DataFrame(columns).to_csv(path)`` writes: an index column with an empty
    name first. Uses pandas when it is installed, else writes the same bytes."""
    try:
        import pandas as pd
    except ImportError:
        names = list(columns)
        rows = len(columns[names[0]])
        with open(path, "w", newline="") as f:
            f.write("," + ",".join(names) + "\n")
            f.writelines(f"{k}," + ",".join(repr(float(columns[c][k])) for c in names) + "\n" for k in range(rows))
    else:
        pd.DataFrame(columns).to_csv(path)


def test_a_pandas_file_with_its_index_gives_a_five_second_signal(tmp_path):
    t = np.linspace(0.0, 5.0, 501)
    pose = trajectory(t)
    path = tmp_path / "traj.csv"
    write_like_pandas(path, {"t": t, **{n: pose[:, i] for i, n in enumerate(NAMES[1:])}})
    assert path.read_text().startswith(",t,x,y,z,phi,theta,psi\n0,0.0,")
    s = signals.from_csv(path, home=HOME, tolerance=0.0)
    # the index column (0 .. 500) is not the time
    assert s.duration == pytest.approx(5.0, abs=1e-12)
    assert s.params["columns"] == list(NAMES) and s.params["units"] == ["s", "m", "m", "m", "rad", "rad", "rad"]
    tt = np.linspace(0.2, 4.8, 233)
    np.testing.assert_allclose(s.sample(tt).pose - HOME, trajectory(tt), atol=1e-9)


def test_units_in_the_header_are_converted(tmp_path):
    t_ms = np.arange(0.0, 2001.0, 10.0)
    pose = trajectory(t_ms * 1e-3)
    path = tmp_path / "units.csv"
    header = "frame;t [ms];x [mm];y_mm;z (m);phi [deg];theta_mrad;psi/rad\n"
    scale = np.array([1e3, 1e3, 1.0, 180.0 / np.pi, 1e3, 1.0])
    with path.open("w") as f:
        f.write(header)
        for k in range(len(t_ms)):
            f.write(";".join([str(k), repr(float(t_ms[k])), *(repr(float(v)) for v in pose[k] * scale)]) + "\n")
    s = signals.from_csv(path, home=HOME, tolerance=0.0)
    assert s.duration == pytest.approx(2.0, abs=1e-12)
    assert s.params["units"] == ["ms", "mm", "mm", "m", "deg", "mrad", "rad"]
    # at the sample times the interpolating spline equals the converted values
    r = s.sample(t_ms[::20] * 1e-3)
    np.testing.assert_allclose(r.pose - HOME, pose[::20], atol=1e-12)
    k = 37
    assert r.pose.shape == (11, 6)
    assert s.sample(t_ms[k] * 1e-3).pose[3] == pytest.approx(pose[k, 3], abs=1e-12)  # phi: from degrees
    assert s.sample(t_ms[k] * 1e-3).pose[0] == pytest.approx(pose[k, 0], abs=1e-12)  # x: from millimetres


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ("".join(f"{k},{k / 10},0,0,0.5,0,0,0\n" for k in range(8)), r"no header line and 8 fields per row: expected exactly 7"),
        ("t,x,y,z,phi,theta,x [mm]\n" + "0,0,0,0,0,0,0\n" * 6, r"columns 2 \('x'\) and 7 \('x \[mm\]'\) both name x"),
        ("t,x,y,z,roll,pitch,yaw\n" + "0,0,0,0,0,0,0\n" * 6, r"no column named phi, theta, psi \(the header has 't', 'x'"),
        ("t [h],x,y,z,phi,theta,psi\n" + "0,0,0,0,0,0,0\n" * 6, r"column 't \[h\]' \(read as t\) has the unit 'h'; expected a time"),
        ("t,x,y,z,phi,theta,psi\n" + "".join(f"{k},0,0,500,0,0,0\n" for k in range(6)), r"z = 500 m: expected \|z\| <= 10 m.*'z \[mm\]'"),
        ("t,x,y,z,phi,theta,psi\n" + "".join(f"{k},0,0,0,0,0,inf\n" for k in range(6)), r"line 2, column 7 \('psi'\): 'inf' is not a finite number"),
        ("t,x,y,z,phi,theta,psi\n" + "".join(f"{k % 3},0,0,0,0,0,0\n" for k in range(6)), r"line 5: t = 0 s is not later than t = 2 s on line 4"),
        ("# nothing\n\n", r"has no data"),
    ],
)
def test_ambiguous_files_are_refused_naming_what_was_found(tmp_path, text, found):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(sx.FileError, match=found) as info:
        signals.from_csv(path)
    assert info.value.path == str(path) and str(path) in str(info.value)


def test_unreadable_files_and_bad_options(tmp_path):
    latin1 = tmp_path / "latin1.csv"
    latin1.write_bytes("t,x,y,z,φ,theta,psi\n".encode().replace("φ".encode(), b"\xe6"))
    with pytest.raises(sx.FileError, match=r"not UTF-8 text: byte 0xE6 on line 1"):
        signals.from_csv(latin1)
    with pytest.raises(sx.FileError, match="cannot be read"):
        signals.from_csv(tmp_path / "missing.csv")
    with pytest.raises(sx.FileError, match="is a directory"):
        signals.from_csv(tmp_path)
    good = tmp_path / "good.csv"
    good.write_text("t,x,y,z,phi,theta,psi\n" + "".join(f"{k * 0.1},0,0,0,0,0,0\n" for k in range(8)))
    with pytest.raises(sx.ArgumentError, match="tolerance"):
        signals.from_csv(good, tolerance=[1e-5, 1e-5])
    with pytest.raises(sx.ArgumentError, match="tolerance"):
        signals.from_csv(good, tolerance=float("nan"))
    with pytest.raises(sx.ArgumentError, match="columns"):
        signals.from_csv(good, columns="txyzabc")
    with pytest.raises(sx.FileError, match=r"columns has 3 entries: expected 7"):
        signals.from_csv(good, columns=[0, 1, 2])
    with pytest.raises(sx.ArgumentError, match="delimiter"):
        signals.from_csv(good, delimiter=";;")
