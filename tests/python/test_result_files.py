"""Result files: written whole or not at all (a killed writer leaves no file under the final
name), page and metadata checksums, and a servohex.FileError naming the file and what is
wrong for every file that is not a sound result: damaged, truncated, foreign, contradicting
its metadata, with wrong types or non-finite values."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import servohex as sx
from servohex import files
from servohex.result import _checksum


@pytest.fixture(scope="module")
def run():
    return sx.simulate("hahn-map", signal=sx.signals.circle(), t_end=0.2)


@pytest.fixture(scope="module")
def saved(run, tmp_path_factory):
    path = run.save(tmp_path_factory.mktemp("saved") / "run.parquet")
    return path, path.read_bytes()


def identical(a, b):
    for f in dataclasses.fields(sx.Result):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if x.shape != y.shape or x.tobytes() != y.tobytes():
                return False
        elif x != y:
            return False
    return True


def file_error(path, *fragments):
    """Loads ``path`` expecting a FileError that names it and every fragment."""
    with pytest.raises(sx.FileError) as info:
        sx.Result.load(path)
    err = info.value
    assert isinstance(err, sx.ServohexError)
    assert err.path == str(path)
    assert str(err).startswith(f"file {path}: ")
    for fragment in fragments:
        assert fragment in str(err), str(err)
    return str(err)


def temporaries(folder):
    return sorted(p.name for p in folder.rglob("*") if files.is_temporary(p))


# --- atomic writes ------------------------------------------------------------------------

WRITER = textwrap.dedent(
    """
    import dataclasses, sys, time
    import numpy as np
    import pyarrow.parquet as pq
    import servohex as sx

    run = sx.simulate("hahn-map", signal=sx.signals.circle(), t_end=0.05)
    write = pq.write_table

    class Stalls:
        # a sink that stops for good after the first megabyte: the writer is mid-file
        def __init__(self, f):
            self.f, self.n = f, 0
        def write(self, data):
            self.f.write(data)
            self.n += len(data)
            if self.n > 1 << 20:
                self.f.flush()
                print("mid-file", flush=True)
                time.sleep(600)
        def __getattr__(self, name):
            return getattr(self.f, name)

    pq.write_table = lambda table, where, **kw: write(table, Stalls(where), **kw)
    # 200 000 samples of noise: about 130 MB that zstd cannot shrink
    rng = np.random.default_rng(1)
    series = ("pose", "pose_ref", "velocity", "velocity_ref", "acceleration", "acceleration_ref", "jerk_ref",
              "u", "z", "p_i", "p_ii", "spool", "force", "supply_flow")
    big = {name: rng.standard_normal((200_000, 6)) for name in series}
    big["t"] = np.arange(200_000) * 1e-3
    dataclasses.replace(run, **big).save(sys.argv[1])
    """
)


def test_a_writer_killed_mid_file_leaves_no_file_under_the_final_name(tmp_path, run):
    target = tmp_path / "big.parquet"
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True)
    try:
        assert writer.stdout.readline().strip() == "mid-file"
        partial = list(tmp_path.iterdir())
        assert [p.name for p in partial] == [f".big.parquet.tmp-{writer.pid}-0"]
        assert partial[0].stat().st_size > 1 << 20
        writer.send_signal(signal.SIGKILL)
        writer.wait(timeout=30)
    finally:
        writer.kill()
    assert not target.exists()
    assert files.is_temporary(partial[0]) and partial[0].exists()  # what the killed writer left, plainly temporary
    # the next write of the name succeeds and removes what the dead writer left
    run.save(target)
    assert identical(sx.Result.load(target), run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.parquet"]


def test_a_failure_mid_file_keeps_the_old_file_and_leaves_no_temporary(tmp_path, run, monkeypatch):
    target = tmp_path / "run.parquet"
    run.save(target)
    before = target.read_bytes()
    short = dataclasses.replace(
        run, **{f.name: getattr(run, f.name)[:5] for f in dataclasses.fields(sx.Result) if isinstance(getattr(run, f.name), np.ndarray)}
    )
    write = pq.write_table

    def fails_halfway(table, where, **kw):
        write(table.slice(0, 2), where, **kw)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pq, "write_table", fails_halfway)
    with pytest.raises(OSError, match="No space left"):
        short.save(target)
    assert target.read_bytes() == before
    assert temporaries(tmp_path) == []
    # a KeyboardInterrupt mid-file likewise
    monkeypatch.setattr(pq, "write_table", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        short.save(tmp_path / "new.parquet")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.parquet"]


def test_every_writer_goes_through_the_atomic_helper(tmp_path, run, monkeypatch):
    # text, JSON, figures and results: each is renamed onto its name, never opened under it
    renamed = []
    replace = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (renamed.append((os.path.basename(a), os.path.basename(b))), replace(a, b))[1])
    files.write_text(tmp_path / "a.md", "# a\n")
    files.write_json(tmp_path / "b.json", {"x": 1.0})
    run.plot(tmp_path / "c.png")
    run.save(tmp_path / "d.parquet")
    from servohex.compare import write_table

    write_table([{"signal": "circle", "controller": "PD", "q_x": 1.0}], tmp_path / "e", title="t")
    assert [b for _, b in renamed] == ["a.md", "b.json", "c.png", "d.parquet", "e.csv", "e.md"]
    assert all(a.startswith(f".{b}.tmp-{os.getpid()}-") for a, b in renamed)
    assert (tmp_path / "c.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="not JSON compliant"):
        files.write_json(tmp_path / "f.json", {"x": float("nan")})
    assert not (tmp_path / "f.json").exists() and temporaries(tmp_path) == []


# --- integrity ------------------------------------------------------------------------------


def test_files_carry_page_checksums_and_a_metadata_checksum(saved):
    path, _ = saved
    meta = pq.read_schema(path).metadata
    assert meta[b"servohex.format"] == b"servohex.result/4"
    assert meta[b"servohex.checksum"] == _checksum(meta).encode()
    assert len(meta[b"servohex.checksum"]) == 64


def test_float_columns_are_byte_stream_split_and_read_back_bit_for_bit(saved, run, tmp_path):
    path, _ = saved
    chunks = pq.ParquetFile(path).metadata.row_group(0)
    encodings = {chunks.column(k).path_in_schema: chunks.column(k).encodings for k in range(chunks.num_columns)}
    assert "BYTE_STREAM_SPLIT" in encodings["pose_x"] and "BYTE_STREAM_SPLIT" in encodings["p_i_0"]
    assert "BYTE_STREAM_SPLIT" not in encodings["controller"]
    assert identical(sx.Result.load(path), run)
    # the same table written as before (dictionary, then plain): byte-stream-split is smaller
    plain = tmp_path / "plain.parquet"
    pq.write_table(pq.read_table(path), plain, compression="zstd")
    assert path.stat().st_size < 0.9 * plain.stat().st_size


def test_label_columns_name_the_run_and_a_file_of_format_3_still_loads(saved, tmp_path, run):
    path, _ = saved
    table = pq.read_table(path)
    assert {name: table.column(name).unique().to_pylist() for name in sx.result.LABELS} == {
        "preset": ["hahn-map"],
        "plant": ["NMNPLV"],
        "controller": ["PD"],
        "signal": ["circle"],
    }
    old = rewrite(
        path, tmp_path / "old.parquet", table=table.drop_columns(list(sx.result.LABELS)), meta=lambda m: m.update({b"servohex.format": b"servohex.result/3"})
    )
    assert identical(sx.Result.load(old), run)
    # a /3 file has no supply-unit default: it must carry it
    file_error(rewrite(old, tmp_path / "none.parquet", info=lambda d: d.pop("supply_unit")), "no 'supply_unit'")
    # a /4 file must carry its labels, and they must agree with the metadata
    file_error(rewrite(path, tmp_path / "x.parquet", table=table.drop_columns(["controller"])), "missing ['controller']")
    k = table.column_names.index("plant")
    other = table.set_column(k, table.schema.field("plant"), pa.array(["RMNP"] * len(run.t)))
    file_error(rewrite(path, tmp_path / "y.parquet", table=other), "column 'plant' does not hold 'NMNPLV'")


def test_the_supply_unit_is_stored_and_a_file_of_format_2_still_loads(saved, tmp_path, run):
    path, _ = saved
    assert run.supply_unit == "kg/s" and sx.Result.load(path).supply_unit == "kg/s"
    # a /2 file has no supply unit: it is that of the valves of its command unit
    old = rewrite(
        path,
        tmp_path / "old.parquet",
        info=lambda d: d.pop("supply_unit"),
        meta=lambda m: m.update({b"servohex.format": b"servohex.result/2"}),
        table=pq.read_table(path).drop_columns(list(sx.result.LABELS)),
    )
    assert sx.Result.load(old).supply_unit == "kg/s"
    # a /4 file must carry it, and one the plants do not give is refused
    file_error(rewrite(path, tmp_path / "none.parquet", info=lambda d: d.pop("supply_unit")), "no 'supply_unit'")
    file_error(rewrite(path, tmp_path / "litres.parquet", info=lambda d: d.update(supply_unit="l/min")), "supply_unit = 'l/min'")


def test_a_flipped_byte_in_a_data_page_is_a_file_error(saved, tmp_path, run):
    path, data = saved
    column = pq.ParquetFile(path).metadata.row_group(0).column(1)
    assert column.path_in_schema == "pose_x"
    start = column.data_page_offset  # byte-stream-split floats: no dictionary page
    bad = tmp_path / "bad.parquet"
    # the first bit in pose_x's pages that changes its values when read without the page check
    for k in range(start + column.total_compressed_size - 1, start, -1):
        damaged = bytearray(data)
        damaged[k] ^= 0x01
        bad.write_bytes(damaged)
        try:
            values = pq.read_table(bad, columns=["pose_x"]).column(0).to_numpy()
        except (pa.ArrowException, OSError):
            continue
        if not np.array_equal(values, run.pose[:, 0]):
            break
    else:
        pytest.fail("no single bit in pose_x's pages changes its values")
    file_error(bad, "CRC checksum verification failed")


def test_changed_metadata_is_a_file_error(saved, tmp_path):
    path, _ = saved
    table = pq.read_table(path)
    meta = dict(table.schema.metadata)
    info = json.loads(meta[b"servohex.result"])
    info["wall_time"] *= 2
    meta[b"servohex.result"] = json.dumps(info).encode()
    pq.write_table(table.replace_schema_metadata(meta), tmp_path / "edited.parquet")
    file_error(tmp_path / "edited.parquet", "does not match its checksum")


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.floats(0.0, 1.0, exclude_max=True), value=st.integers(0, 255))
def test_any_changed_byte_is_a_file_error_or_changes_nothing(saved, tmp_path, where, value):
    path, data = saved
    k = int(where * len(data))
    if data[k] == value:
        return
    damaged = bytearray(data)
    damaged[k] = value
    bad = tmp_path / "changed.parquet"
    bad.write_bytes(damaged)
    try:
        loaded = sx.Result.load(bad)
    except sx.FileError as err:
        assert err.path == str(bad)  # noqa: PT017 (either outcome holds the property: a damaged file names itself)
        return
    assert identical(loaded, sx.Result.load(path)), f"byte {k} set to {value} changed the result silently"


@pytest.mark.parametrize("keep", [0, 3, 4, 100, 0.5, 0.9, -8, -1])
def test_truncated_files_are_file_errors(saved, tmp_path, keep):
    _, data = saved
    n = int(keep * len(data)) if isinstance(keep, float) else (keep if keep >= 0 else len(data) + keep)
    bad = tmp_path / "cut.parquet"
    bad.write_bytes(data[:n])
    file_error(bad, "not a readable Parquet file")


def test_files_that_are_not_results_are_file_errors(tmp_path):
    text = tmp_path / "notes.parquet"
    text.write_text("time,x\n0,1\n")
    file_error(text, "not a readable Parquet file")
    binary = tmp_path / "noise.parquet"
    binary.write_bytes(bytes(range(256)) * 4 + b"PAR1")
    file_error(binary, "not a readable Parquet file")
    folder = tmp_path / "folder.parquet"
    folder.mkdir()
    file_error(folder, "is not a regular file")
    with pytest.raises(FileNotFoundError):
        sx.Result.load(tmp_path / "missing.parquet")
    # what pandas writes: an index column and its own metadata, no servohex metadata
    foreign = pa.table({"t": [0.0, 0.001], "x": [0.0, 1.0], "__index_level_0__": [0, 1]}).replace_schema_metadata(
        {b"pandas": json.dumps({"index_columns": ["__index_level_0__"], "columns": []}).encode()}
    )
    pq.write_table(foreign, tmp_path / "pandas.parquet")
    file_error(tmp_path / "pandas.parquet", "not a servohex result file", "no servohex.format")


# --- data and metadata that disagree -----------------------------------------------------------


def rewrite(source, target, *, info=None, meta=None, table=None):
    """``source`` rewritten to ``target`` with edits and a fresh metadata checksum, so that
    the checks behind the checksum are what fails."""
    table = pq.read_table(source) if table is None else table
    m = dict(pq.read_schema(source).metadata)
    if info is not None:
        data = json.loads(m[b"servohex.result"])
        info(data)
        m[b"servohex.result"] = json.dumps(data).encode()
    if meta is not None:
        meta(m)
    m[b"servohex.checksum"] = _checksum(m).encode()
    pq.write_table(table.replace_schema_metadata(m), target, write_page_checksum=True)
    return target


FLOAT64 = pa.float64()


def replace_column(table, name, values, type=FLOAT64):
    k = table.column_names.index(name)
    field = table.schema.field(name).with_type(type).with_nullable(True)
    return table.set_column(k, field, pa.array(values, type=type))


def drop_leg(table, leg):
    return table.drop_columns([c for c in table.column_names if c.endswith(f"_{leg}") and not c.startswith("pose")])


def set_key(key, value):
    def edit(info):
        info[key] = value

    return edit


def test_metadata_that_contradicts_the_data_is_a_file_error(saved, tmp_path, run):
    path, _ = saved
    out = tmp_path / "x.parquet"
    # n_legs = 5 while the file has six leg columns: it used to drop a leg silently
    file_error(rewrite(path, out, info=set_key("n_legs", 5)), "n_legs = 5", "6 legs")
    # n_legs and the columns agree but not with the configuration
    file_error(rewrite(path, out, info=set_key("n_legs", 5), table=drop_leg(pq.read_table(path), 5)), "n_legs = 5", "configuration has 6 legs")
    file_error(rewrite(path, out, table=pq.read_table(path).drop_columns(["p_i_3"])), "missing ['p_i_3']")
    extra = pq.read_table(path).append_column(pa.field("u_6", pa.float64()), pa.array(np.zeros(len(run.t))))
    file_error(rewrite(path, out, table=extra), "unexpected ['u_6']")
    file_error(rewrite(path, out, info=set_key("events", [[0.1, 7, 1]])), "end-stop event [0.1, 7, 1]")
    file_error(rewrite(path, out, info=set_key("status", "fine")), "status = 'fine'")
    file_error(rewrite(path, out, info=set_key("status", "failed")), "status 'failed' with error None")
    file_error(rewrite(path, out, info=set_key("command_unit", "psi")), "command_unit = 'psi'")
    file_error(rewrite(path, out, info=set_key("t_reached", 0.1)), "after t_reached = 0.1 s")
    file_error(rewrite(path, out, info=lambda d: d.pop("plant")), "no 'plant'")
    file_error(rewrite(path, out, info=set_key("integrator_stats", {"evaluations": -1})), "integrator_stats")


def test_bad_metadata_text_is_a_file_error(saved, tmp_path):
    path, _ = saved
    out = tmp_path / "x.parquet"
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.result": b"{not json"})), "servohex.result is not valid JSON")
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.result": b"[1, 2]"})), "JSON list, expected an object")
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.config": b"\xff\xfe[geometry]"})), "servohex.config is not UTF-8")
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.config": b"[geometry]\nlegs = 'x'"})), "servohex.config does not load")
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.format": b"servohex.result/9"})), "format 'servohex.result/9'")
    # an old-format file cannot hold a checksum: the format tag was damaged
    file_error(rewrite(path, out, meta=lambda m: m.update({b"servohex.format": b"servohex.result/1"})), "has no checksum")


def test_wrong_types_and_non_finite_values_are_file_errors(saved, tmp_path, run):
    path, _ = saved
    out = tmp_path / "x.parquet"
    table = pq.read_table(path)
    n = len(run.t)
    single = replace_column(table, "z_2", run.z[:, 2].astype(np.float32), pa.float32())
    file_error(rewrite(path, out, table=single), "column 'z_2' is float", "expected double")
    file_error(rewrite(path, out, table=replace_column(table, "t", np.arange(n), pa.int64())), "column 't' is int64")
    file_error(
        rewrite(path, out, table=replace_column(table, "pose_x", [*run.pose[:-1, 0], np.nan])), f"'pose_x' holds the non-finite value nan at row {n - 1}"
    )
    file_error(rewrite(path, out, table=replace_column(table, "p_i_0", [np.inf, *run.p_i[1:, 0]])), "'p_i_0' holds the non-finite value inf at row 0")
    file_error(rewrite(path, out, table=replace_column(table, "u_1", [None, *run.u[1:, 1]])), "'u_1' has 1 missing values")
    backwards = run.t.copy()
    backwards[[3, 4]] = backwards[[4, 3]]
    file_error(rewrite(path, out, table=replace_column(table, "t", backwards)), "column 't' is not increasing: t[3]")
    wrong_unit = table.set_column(table.column_names.index("force_0"), table.schema.field("force_0").with_metadata({"unit": "kN"}), table.column("force_0"))
    file_error(rewrite(path, out, table=wrong_unit), "column 'force_0' has unit b'kN', expected 'N'")


def test_supply_flow_may_be_nan_for_a_plant_without_a_supply_model(tmp_path):
    r = sx.simulate("hahn-map", plant="LMLP", signal=sx.signals.circle(), t_end=0.02)
    assert np.isnan(r.supply_flow).all()
    again = sx.Result.load(r.save(tmp_path / "lmlp.parquet"))
    assert identical(again, r)


def test_save_refuses_series_of_the_wrong_shape(run, tmp_path):
    with pytest.raises(sx.ArgumentError, match=r"Result.z has shape \(201, 5\), expected \(201, 6\)"):
        dataclasses.replace(run, z=run.z[:, :5]).save(tmp_path / "x.parquet")
    assert list(tmp_path.iterdir()) == []


def test_a_bad_file_is_one_line_on_the_command_line(tmp_path):
    # servohex compare --resume reads saved results: a damaged one names the file and the remedy
    out = tmp_path / "cmp"
    done = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "compare", "--signal", "circle", "--controllers", "PD", "--t-end", "0.05", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["state"] = "incomplete"
    (out / "manifest.json").write_text(json.dumps(manifest))
    result = out / "results" / "circle__PD.parquet"
    result.write_bytes(result.read_bytes()[:-100])
    again = subprocess.run(
        [sys.executable, "-m", "servohex.cli", "compare", "--signal", "circle", "--controllers", "PD", "--t-end", "0.05", "--out", str(out), "--resume"],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert again.returncode == 1
    assert again.stderr.startswith(f"servohex: error: file {result}: not a readable Parquet file")
    assert "remove it and resume to run it again" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1 and "Traceback" not in again.stderr
