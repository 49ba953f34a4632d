"""Stopping long work: a study (reproduce, compare) saves each run as its batch returns,
keeps manifest.json, says it is incomplete when interrupted, and --resume / resume=True runs
only what is missing and ends with the summary of an uninterrupted study."""

import csv
import dataclasses
import json
import signal
import subprocess
import sys
import threading
import time

import pytest

import servohex as sx
from servohex import compare, files, reproduce
from servohex.result import Result

CONTROLLERS = ["PD", "MS", "PVG", "CF-RM", "FL-RMNP", "SM"]
TIMING = {"cpu_median_us", "cpu_p99_us"}  # CPU time differs from run to run


def summary(path):
    """The rows of a summary table without the CPU-time columns."""
    with path.open() as f:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)]


def manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


def sound(folder):
    """No temporary file anywhere; every result file loads and is listed in the manifest."""
    assert [p for p in folder.rglob("*") if files.is_temporary(p)] == []
    saved = sorted(p.name for p in (folder / "results").iterdir())
    for name in saved:
        sx.Result.load(folder / "results" / name)
    assert saved == sorted(r["file"].split("/")[-1] for r in manifest(folder)["runs"])
    return saved


class Interrupts:
    """simulate_many that raises KeyboardInterrupt in batch ``at`` (counted from 0), as the
    core does on Ctrl-C, and counts the runs it was given; the batches are of two runs on any
    machine."""

    def __init__(self, monkeypatch, at=None):
        self.real = sx.simulation.simulate_many
        self.at, self.batches, self.runs = at, 0, 0
        monkeypatch.setattr(compare, "simulate_many", self)
        monkeypatch.setattr(compare, "BATCH_PER_CORE", 1)
        monkeypatch.setattr(compare.os, "cpu_count", lambda: 2)

    def __call__(self, runs, **kw):
        if self.batches == self.at:
            self.batches += 1
            raise KeyboardInterrupt
        self.batches += 1
        self.runs += len(runs)
        return self.real(runs, **kw)


def test_sigint_to_reproduce_then_resume_gives_the_summary_of_an_uninterrupted_run(tmp_path, ctrl_c):
    reference = tmp_path / "reference"
    reproduce.hahn2005(reference, signals=["circle"], controllers=CONTROLLERS)
    out = tmp_path / "study"
    command = [sys.executable, "-m", "servohex.cli", "reproduce", "hahn2005", "--signals", "circle", "--controllers", ",".join(CONTROLLERS), "--out", str(out)]
    study = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and study.poll() is None:
            try:
                if len(manifest(out)["runs"]) >= 2:
                    break
            except (FileNotFoundError, json.JSONDecodeError):
                pass  # not written yet (a reader may also see a file being replaced)
            time.sleep(0.01)
        study.send_signal(signal.SIGINT)
        _, stderr = study.communicate(timeout=120)
    finally:
        study.kill()
    assert study.returncode == 130, stderr
    state = manifest(out)
    assert state["state"] == "incomplete" and 2 <= len(state["runs"]) < len(CONTROLLERS)
    assert not (out / "summary.csv").exists() and not (out / "summary.md").exists()
    saved = sound(out)
    (line,) = stderr.strip().splitlines()[-1:]
    assert line.startswith(f"servohex: interrupted: {len(saved)} of {len(CONTROLLERS)} runs saved in {out} (incomplete")
    assert line.endswith(f"--signals circle --controllers {','.join(CONTROLLERS)} --resume")
    assert "Traceback" not in stderr
    # the command of that line finishes the study, running only what is missing
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, check=False, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"note: resumed: {len(saved)} of {len(CONTROLLERS)} runs loaded" in resumed.stdout
    assert manifest(out)["state"] == "complete"
    assert sound(out) == sorted(f"circle__{c}.parquet" for c in CONTROLLERS)
    assert summary(out / "summary.csv") == summary(reference / "summary.csv")
    assert summary(out / "quality.csv") == summary(reference / "quality.csv")
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in reference.iterdir())


def test_keyboard_interrupt_in_hahn2005_keeps_finished_runs_and_resume_runs_the_rest(tmp_path, monkeypatch):
    args = {"signals": ["circle"], "controllers": CONTROLLERS, "figure_controllers": ["PD"], "t_end": 0.5}
    reproduce.hahn2005(tmp_path / "reference", **args)
    out = tmp_path / "study"
    first = Interrupts(monkeypatch, at=1)
    with pytest.raises(KeyboardInterrupt) as info:
        reproduce.hahn2005(out, **args)
    m = info.value.manifest
    assert (m.saved, m.planned, m.complete) == (first.runs, len(CONTROLLERS), False) and first.runs > 0
    assert f"{first.runs} of {len(CONTROLLERS)} runs saved in {out}; resume=True finishes the rest" in info.value.__notes__
    assert manifest(out)["state"] == "incomplete" and sorted(p.name for p in out.iterdir()) == ["manifest.json", "results"]
    sound(out)
    second = Interrupts(monkeypatch)
    study = reproduce.hahn2005(out, resume=True, **args)
    assert second.runs == len(CONTROLLERS) - first.runs
    assert f"resumed: {first.runs} of {len(CONTROLLERS)} runs loaded from {out / 'results'}" in study.notes
    assert manifest(out)["state"] == "complete"
    assert summary(out / "summary.csv") == summary(tmp_path / "reference" / "summary.csv")
    assert "resumed:" in (out / "summary.md").read_text()
    # resuming a complete study runs nothing and writes the same tables
    third = Interrupts(monkeypatch)
    reproduce.hahn2005(out, resume=True, **args)
    assert third.runs == 0 and summary(out / "summary.csv") == summary(tmp_path / "reference" / "summary.csv")


def test_a_batch_the_core_stopped_keeps_its_finished_runs(tmp_path, monkeypatch):
    real = sx.simulation.simulate_many

    def stopped(runs, **kw):
        # Ctrl-C in the core: the first run had finished, the others are partial
        results = real(runs, **kw)
        err = KeyboardInterrupt("interrupted at t = 0.02 s")
        err.results = [results[0]] + [dataclasses.replace(r, status="interrupted", error="interrupted") for r in results[1:]]
        raise err

    monkeypatch.setattr(compare, "simulate_many", stopped)
    with pytest.raises(KeyboardInterrupt) as info:
        compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=0.05, out=tmp_path)
    assert info.value.manifest.saved == 1
    assert sound(tmp_path) == ["circle__PD.parquet"]


def test_ctrl_c_while_saving_saves_the_rest_of_the_batch(tmp_path, monkeypatch):
    save = Result.save
    calls = []
    lock = threading.Lock()  # the batch's files are written by a thread each

    def interrupted_once(self, path):
        with lock:
            calls.append(path.name)
            first = len(calls) == 1
        if first:
            raise KeyboardInterrupt
        return save(self, path)

    monkeypatch.setattr(Result, "save", interrupted_once)
    with pytest.raises(KeyboardInterrupt) as info:
        compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=0.05, out=tmp_path)
    # the batch's two files are written at once; the interrupted one is written again
    assert sorted(calls) == ["circle__MS.parquet", "circle__PD.parquet", "circle__PD.parquet"]
    assert info.value.manifest.saved == 2 and sound(tmp_path) == ["circle__MS.parquet", "circle__PD.parquet"]
    assert manifest(tmp_path)["state"] == "incomplete"


def test_a_failed_save_fails_the_batch_once_the_others_are_saved_and_listed(tmp_path, monkeypatch):
    save = Result.save

    def full_disk_for_pd(self, path):
        if path.name == "circle__PD.parquet":
            raise OSError(28, "No space left on device")
        return save(self, path)

    monkeypatch.setattr(Result, "save", full_disk_for_pd)
    monkeypatch.setattr(compare.os, "cpu_count", lambda: 2)  # both runs in one batch
    with pytest.raises(OSError, match="No space left on device"):
        compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=0.05, out=tmp_path)
    assert [r["label"] for r in manifest(tmp_path)["runs"]] == ["MS"] and sound(tmp_path) == ["circle__MS.parquet"]
    assert manifest(tmp_path)["state"] == "incomplete"


def test_a_batch_is_saved_while_the_next_one_runs(tmp_path, monkeypatch):
    real, save = sx.simulation.simulate_many, Result.save
    batches, second = [], threading.Event()

    def simulate_many(runs, **kw):
        batches.append(len(runs))
        if len(batches) == 2:
            second.set()
        return real(runs, **kw)

    def save_once_the_next_batch_runs(self, path):
        if path.name == "circle__PD.parquet":  # the first batch's file
            assert second.wait(timeout=30), "the first batch was saved before the second ran"
        return save(self, path)

    monkeypatch.setattr(compare, "simulate_many", simulate_many)
    monkeypatch.setattr(Result, "save", save_once_the_next_batch_runs)
    monkeypatch.setattr(compare.os, "cpu_count", lambda: 1)  # batches of one run
    compare.compare("hahn-map", signals=["circle"], controllers=["PD", "MS"], t_end=0.05, out=tmp_path)
    assert batches == [1, 1] and sound(tmp_path) == ["circle__MS.parquet", "circle__PD.parquet"]
    assert manifest(tmp_path)["state"] == "complete"


def test_resume_refuses_a_folder_of_another_study_and_a_new_study_an_incomplete_folder(tmp_path, monkeypatch):
    args = {"signals": ["circle"], "controllers": ["PD", "MS", "SM"], "t_end": 0.05}
    Interrupts(monkeypatch, at=1)
    with pytest.raises(KeyboardInterrupt):
        compare.compare("hahn-map", out=tmp_path, **args)
    with pytest.raises(sx.ArgumentError, match=r"holds an incomplete compare study \(\d of 3 runs saved\); resume it"):
        compare.compare("hahn-map", out=tmp_path, **args)
    with pytest.raises(sx.ArgumentError, match=r"started with other arguments: t_end 0.05 there, 0.1 now"):
        compare.compare("hahn-map", out=tmp_path, resume=True, **{**args, "t_end": 0.1})
    with pytest.raises(sx.ArgumentError, match=r"controllers \['PD', 'MS', 'SM'\] there, \['PD', 'MS'\] now"):
        compare.compare("hahn-map", out=tmp_path, resume=True, **{**args, "controllers": ["PD", "MS"]})
    with pytest.raises(sx.ArgumentError, match=r"configuration 'hahn-map' .* there, 'hahn-map' .* now"):
        compare.compare(sx.load("hahn-map").replace({"control.pd.kp": 1.5}), out=tmp_path, resume=True, **args)
    with pytest.raises(sx.ArgumentError, match="study 'compare' there, 'hahn2005' now"):
        reproduce.hahn2005(tmp_path, resume=True, signals=["circle"], controllers=["PD", "MS", "SM"], t_end=0.05)
    with pytest.raises(sx.ArgumentError, match=r"has no manifest\.json, so there is no study to resume"):
        compare.compare("hahn-map", out=tmp_path / "empty", resume=True, **args)
    assert manifest(tmp_path)["state"] == "incomplete"


def test_resume_reruns_a_missing_file_and_refuses_a_damaged_manifest(tmp_path, monkeypatch):
    args = {"signals": ["circle"], "controllers": ["PD", "MS"], "t_end": 0.05}
    compare.compare("hahn-map", out=tmp_path, **args)
    (tmp_path / "results" / "circle__MS.parquet").unlink()
    counted = Interrupts(monkeypatch)
    again = compare.compare("hahn-map", out=tmp_path, resume=True, **args)
    assert counted.runs == 1
    assert "results/circle__MS.parquet was listed as finished but is missing: it runs again" in again.notes
    assert sound(tmp_path) == ["circle__MS.parquet", "circle__PD.parquet"]
    (tmp_path / "manifest.json").write_bytes(b"\xff{")
    with pytest.raises(sx.FileError, match=r"manifest\.json: not a study manifest: not JSON text") as info:
        compare.compare("hahn-map", out=tmp_path, resume=True, **args)
    assert info.value.path == str(tmp_path / "manifest.json")
    (tmp_path / "manifest.json").write_text(json.dumps({"format": "servohex.study/1", "study": "compare", "state": "done"}))
    with pytest.raises(sx.FileError, match="manifest entry 'arguments' = None: expected a JSON dict"):
        compare.compare("hahn-map", out=tmp_path, resume=True, **args)


def test_a_new_study_over_a_complete_one_removes_what_the_old_one_wrote(tmp_path):
    compare.compare("hahn-map", out=tmp_path, signals=["circle", "ball"], controllers=["PD"], t_end=0.05)
    assert (tmp_path / "ball_tracking.png").exists() and (tmp_path / "results" / "ball__PD.parquet").exists()
    (tmp_path / "mine.txt").write_text("not the study's")
    c = compare.compare("hahn-map", out=tmp_path, signals=["circle"], controllers=["PD"], t_end=0.05)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "circle_errors.png",
        "circle_spatial.png",
        "circle_tracking.png",
        "manifest.json",
        "mine.txt",
        "quality.csv",
        "quality.md",
        "quality.png",
        "results",
    ]
    assert sound(tmp_path) == ["circle__PD.parquet"]
    assert set(c.paths) == {tmp_path / f for f in manifest(tmp_path)["files"]} | {tmp_path / "results" / "circle__PD.parquet"}


def test_nanua_resumes_too(tmp_path, monkeypatch):
    Interrupts(monkeypatch, at=1)
    with pytest.raises(KeyboardInterrupt) as info:
        reproduce.nanua(tmp_path, t_end=0.2, settle=0.2)
    saved = info.value.manifest.saved
    assert 0 < saved < 3 and not (tmp_path / "step.csv").exists()
    counted = Interrupts(monkeypatch)
    study = reproduce.nanua(tmp_path, t_end=0.2, settle=0.2, resume=True)
    assert counted.runs == 3 - saved and [r["controller"] for r in study.rows] == ["RATE", "FORCE", "FORCE-FF"]
    assert manifest(tmp_path)["state"] == "complete" and sound(tmp_path) == ["step__FORCE-FF.parquet", "step__FORCE.parquet", "step__RATE.parquet"]
    with pytest.raises(sx.ArgumentError, match=r"settle 0\.2 there, 3\.0 now"):
        reproduce.nanua(tmp_path, t_end=0.2, resume=True)
