"""Identification (servohex.identification): config parameters fitted to synthetic
measurements of a preset whose parameters were moved by up to 30 %, with sensor noise and
quantisation, on the single-actuator bench and on a full plant; the intervals against the
truth over noise seeds, with the noise levels given and estimated; parameters the record
cannot determine; failed trial simulations; bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import servohex as sx
from servohex.actuator import actuator_bench
from servohex.cli import main
from servohex.identification import fit as fit_module, noise_level, read_measured
from servohex.identification.models import BenchModel

TS = 1e-3
N = 400
# the truth: the preset with these factors (within +-30 %)
FACTORS = {
    "friction.viscous": 1.3,
    "friction.coulomb": 0.7,
    "pneumatic.valve.discharge_coefficient": 1.2,
    "pneumatic.valve.natural_frequency": 0.75,
}
# sensors: (noise sigma, quantum) as the core's sensor model y = q(x + n) (plant/sensors.rs)
Z_SENSOR = (5e-6, 1e-6)
P_SENSOR = (500.0, 100.0)
# their noise levels: the noise and the rounding error (uniform over a quantum) together
SIGMA_Z = float(np.hypot(Z_SENSOR[0], Z_SENSOR[1] / np.sqrt(12)))
SIGMA_P = float(np.hypot(P_SENSOR[0], P_SENSOR[1] / np.sqrt(12)))


@pytest.fixture(scope="module")
def preset() -> sx.Config:
    return sx.load("hahn-map")


def _value(cfg: sx.Config, key: str) -> float:
    node = cfg.to_dict()
    for part in key.split("."):
        node = node[part]
    return float(node)


@pytest.fixture(scope="module")
def truth(preset: sx.Config) -> sx.Config:
    return preset.replace({k: _value(preset, k) * f for k, f in FACTORS.items()})


def _command() -> np.ndarray:
    """Valve command fractions: 20 samples at rest, then a 6 Hz square wave with a 17 Hz
    sine on top (velocity reversals for friction, pressure transients for the valve)."""
    k = np.arange(N)
    u = np.zeros(N)
    u[20:] = 0.35 * np.sign(np.sin(2 * np.pi * 6.0 * k[20:] * TS)) + 0.1 * np.sin(2 * np.pi * 17.0 * k[20:] * TS)
    return u


def _every(cfg: sx.Config) -> int:
    """Bench steps per sample TS at the bench's default step (the config's sample time over
    max(substeps, 4), divided further where a mode of the bench needs it): a record every TS."""
    return round(TS / actuator_bench(cfg, t_end=TS).dt)


@pytest.fixture(scope="module")
def bench_run(truth: sx.Config):
    run = actuator_bench(truth, command=_command(), command_dt=TS, t_end=(N - 1) * TS, record_every=_every(truth))
    assert run.status == "completed" and run.t.size == N and not run.events
    return run


def _sensor(x: np.ndarray, sensor: tuple[float, float], rng: np.random.Generator) -> np.ndarray:
    sigma, quantum = sensor
    return np.round((x + rng.normal(0.0, sigma, x.size)) / quantum) * quantum


def _measured(run, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "t [ms]": run.t * 1e3,
        "u [V]": run.command,
        "z [mm]": _sensor(run.z, Z_SENSOR, rng) * 1e3,
        "p_i [bar]": _sensor(run.p_i, P_SENSOR, rng) * 1e-5,
        "p_ii [bar]": _sensor(run.p_ii, P_SENSOR, rng) * 1e-5,
    }


def test_bench_recovers_the_perturbed_parameters(preset, truth, bench_run, tmp_path):
    fit = sx.identify(_measured(bench_run, 1), preset, params=list(FACTORS))
    assert fit.converged
    for key in FACTORS:
        p = fit[key]
        true = _value(truth, key)
        assert p.identifiable and p.covers(true), (key, p.value, p.interval, true)
        # the data move it: the start (the preset) lies far outside the interval
        assert not p.covers(p.start)
        assert abs(p.value - true) < 0.01 * true
        # the simulated cost at the interval ends is what the linearisation says
        assert p.linear and all(0.8 < x < 1.25 for x in p.linearity)
    # the noise levels estimated from the residuals are those of the sensors
    levels = {c.name: c.noise for c in fit.channels}
    assert levels["z_0"] == pytest.approx(SIGMA_Z, rel=0.15)
    assert levels["p_i_0"] == pytest.approx(SIGMA_P, rel=0.15)
    assert fit.identified[: len(FACTORS)] == list(FACTORS)
    # the start state on linear scales (1 mm, 1 bar), near the lead-in means
    assert [(p.key, p.scale) for p in fit.initial_state] == [("initial.z", "linear"), ("initial.p_i", "linear"), ("initial.p_ii", "linear")]
    assert abs(fit["initial.z"].value - bench_run.z[0]) < 3 * SIGMA_Z and abs(fit["initial.p_i"].value - bench_run.p_i[0]) < 3 * SIGMA_P
    assert fit.failed_trials == 0
    paths = fit.save(tmp_path / "fit")
    assert sorted(p.name for p in paths) == ["fit.json", "fit.md", "fit.png", "identified.toml", "residuals.png"]
    report = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert "finite differences" in report["sensitivities"]
    assert [p["key"] for p in report["parameters"]] == list(FACTORS)
    assert sx.load(tmp_path / "fit" / "identified.toml") == fit.config


# Coverage over 10 seeds: a correct 95 % interval covers the truth in X ~ Binomial(10, 0.95)
# of 10 fits, P(X <= 6) = 1.0e-3; for four parameters a false failure has a probability below
# 4.1e-3 (union bound; the fits of one seed share the noise). A threshold of 8 would fail a
# correct interval with 1.2 % per parameter, 4.6 % for four. The seeds do not move the result:
# 9, 10, 9, 9 of 10 with the noise given (seeds 0-9), 9, 10, 9, 9 estimated (seeds 10-19);
# over seeds 0-19 18, 20, 18, 17 given and 18, 20, 18, 18 estimated.
COVERED_OF_10 = 7


def test_bench_intervals_cover_the_truth_with_the_noise_given(preset, truth, bench_run):
    # each seed a full fit from the preset; noise levels given (the sensors' own), so that
    # a fit is one round; the intervals are the 95 % ones of every single fit
    noise = {"z": SIGMA_Z, "p_i": SIGMA_P, "p_ii": SIGMA_P}
    covered = dict.fromkeys(FACTORS, 0)
    for seed in range(10):
        fit = sx.identify(_measured(bench_run, seed), preset, params=list(FACTORS), noise=noise)
        # the true weights: s^2 = |r|^2 / (m - p) is chi^2_{m-p} / (m - p), m - p = 1193, sd 0.04
        assert 0.85 < fit.residual_variance < 1.15, (seed, fit.residual_variance)
        for key in FACTORS:
            covered[key] += fit[key].covers(_value(truth, key))
    assert all(c >= COVERED_OF_10 for c in covered.values()), covered


def test_bench_intervals_cover_the_truth_with_the_noise_estimated(preset, truth, bench_run):
    # the default path: noise levels from second differences, a first fit, noise levels from
    # its residuals, the final fit; other seeds than above
    covered = dict.fromkeys(FACTORS, 0)
    for seed in range(10, 20):
        fit = sx.identify(_measured(bench_run, seed), preset, params=list(FACTORS))
        assert all(c.noise_estimated for c in fit.channels)
        for key in FACTORS:
            covered[key] += fit[key].covers(_value(truth, key))
    assert all(c >= COVERED_OF_10 for c in covered.values()), covered


@pytest.fixture(scope="module")
def viscous_only(preset: sx.Config):
    """Measurements of the preset with only the viscous friction moved (x 1.3)."""
    true = preset.replace({"friction.viscous": 52.0})
    run = actuator_bench(true, command=_command(), command_dt=TS, t_end=(N - 1) * TS, record_every=_every(true))
    return _measured(run, 7)


def test_confounded_valve_parameters_are_not_identifiable(preset, viscous_only):
    # the edge flow is alpha_D pi d h psi (Hahn eq. 12a, Hahn eq. 12c): the discharge coefficient
    # and the edge diameter act only as their product
    params = ["friction.viscous", "pneumatic.valve.discharge_coefficient", "pneumatic.valve.edge_diameter"]
    fit = sx.identify(viscous_only, preset, params=params)
    for key in params[1:]:
        p = fit[key]
        assert not p.identifiable and p.value is None and p.interval is None
        assert "rank deficient" in p.reason and "discharge_coefficient" in p.reason and "edge_diameter" in p.reason
    assert fit.condition_number > 1e8
    viscous = fit["friction.viscous"]
    assert viscous.identifiable and viscous.covers(52.0) and not viscous.covers(40.0)
    assert fit.rounds[0]["not_identifiable"] == params[1:] and fit.rounds[-1]["not_identifiable"] == []
    assert fit.config == preset.replace({"friction.viscous": viscous.value})
    assert "not identifiable" in fit.to_markdown()


def test_unexcited_end_stop_is_not_identifiable(preset, viscous_only):
    # the piston never reaches a stop: the record holds nothing of the stop's stiffness
    fit = sx.identify(viscous_only, preset, params=["friction.viscous", "end_stops.stiffness"])
    stop = fit["end_stops.stiffness"]
    assert not stop.identifiable and stop.value is None and "rank deficient" in stop.reason
    assert fit["friction.viscous"].covers(52.0)
    assert fit.to_dict()["parameters"][1]["value"] is None


def test_interval_over_a_curved_valley_is_called_approximate(preset):
    # a slow, small command seen by the position sensor alone: the valve damping acts on z
    # only through a lag that the start pressures and the friction can also make, and the
    # valley of the cost is curved; the linearised interval is not borne out at its ends
    k = np.arange(200)
    run = actuator_bench(preset, command=0.05 * np.sin(2 * np.pi * 3.0 * k * TS), command_dt=TS, t_end=199 * TS, record_every=_every(preset))
    fit = sx.identify(_measured(run, 7), preset, params=["friction.viscous", "pneumatic.valve.damping"], outputs=["z"], noise={"z": 5e-6})
    damping = fit["pneumatic.valve.damping"]
    assert damping.identifiable and not damping.linear and min(damping.linearity) > 10.0
    assert "interval approximate" in fit.to_markdown()


def _plant_record(truth: sx.Config, seed: int):
    """Six legs driven open loop by square waves of different frequencies, measured by the
    core's sensor models (noise and quantisation, sx.Simulation(sensors=...))."""
    n = 151
    k = np.arange(n)
    u = np.zeros((n, 6))
    for i in range(6):
        u[10:, i] = 0.6 * np.sign(np.sin(2 * np.pi * (8 + 2 * i) * k[10:] * TS + i))
    sensors = {"z": {"noise": Z_SENSOR[0], "quantum": Z_SENSOR[1]}, "pressure": {"noise": P_SENSOR[0], "quantum": P_SENSOR[1]}}
    sim = sx.Simulation(truth, signal=sx.signals.step(home=truth, height=0.0), t_end=(n - 1) * TS, sensors=sensors, sensor_seed=seed)
    measured: dict[str, list[np.ndarray]] = {"z": [], "p_i": [], "p_ii": []}
    for uk in u:
        y = sim.measurements()
        for name in measured:
            measured[name].append(getattr(y, name))
        sim.step(uk)
    result = sim.result()
    columns = {"t": result.t}
    for i in range(6):
        columns[f"u_{i} [V]"] = u[:, i]
        for name, rows in measured.items():
            columns[f"{name}_{i}"] = np.asarray(rows)[:, i]
    return columns, result


def test_full_plant_open_loop_recovers_parameters(preset, tmp_path):
    truth = preset.replace({"friction.viscous": 50.0, "pneumatic.valve.discharge_coefficient": 0.56})
    params = ["friction.viscous", "pneumatic.valve.discharge_coefficient"]
    columns, result = _plant_record(truth, seed=3)
    fit = sx.identify(columns, preset, plant="NMNPLV", params=params)
    assert fit.model.startswith("NMNPLV") and [p.key for p in fit.initial_state] == [f"initial.{d}" for d in ("x", "y", "z", "phi", "theta", "psi")]
    for key in params:
        p = fit[key]
        assert p.covers(_value(truth, key)) and not p.covers(p.start), (key, p.interval)
    assert all(p.scale == "linear" for p in fit.initial_state)
    # a servohex result (noise-free states) as the measured file: the truth to many digits
    path = result.save(tmp_path / "run.parquet")
    exact = sx.identify(path, preset, plant="NMNPLV", params=params)
    assert [c.name for c in exact.channels if c.series == "acceleration"] == [f"acceleration_{d}" for d in ("x", "y", "z", "phi", "theta", "psi")]
    for key in params:
        assert exact[key].value == pytest.approx(_value(truth, key), rel=1e-8)


def test_record_columns_units_and_legs(tmp_path):
    path = tmp_path / "rec.csv"
    rows = "\n".join(f"{k},{0.5 if k > 3 else 0.0},{100 + k},{4.0},{4.1}" for k in range(12))
    path.write_text("# bench record\ntime (ms);u/mV;z [mm];p_i [bar];p_ii [bar]\n".replace(",", ";") + rows.replace(",", ";") + "\n")
    rec = read_measured(path)
    assert rec.n_legs == 1 and rec.command_unit == "V" and rec.ts == pytest.approx(1e-3)
    assert rec.u[5, 0] == pytest.approx(5e-4) and rec.z[2, 0] == pytest.approx(0.102) and rec.p_ii[0, 0] == pytest.approx(4.1e5)
    assert rec.lead_in() == 4 and rec.channels() == ["z", "p_i", "p_ii"]
    # a logger's Parquet table: the unit as field metadata
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields = [
        pa.field("t", pa.float64(), metadata={"unit": "s"}),
        pa.field("u_0", pa.float64(), metadata={"unit": "mA"}),
        pa.field("z_0", pa.float64(), metadata={"unit": "mm"}),
    ]
    table = pa.Table.from_arrays([pa.array(np.arange(12) * TS), pa.array(np.ones(12)), pa.array(np.full(12, 250.0))], schema=pa.schema(fields))
    pq.write_table(table, tmp_path / "logger.parquet")
    rec = read_measured(tmp_path / "logger.parquet")
    assert rec.command_unit == "A" and rec.u[0, 0] == pytest.approx(1e-3) and rec.z[0, 0] == pytest.approx(0.25) and rec.p_i is None
    # a header wider than a record can be is refused before anything is sized by it
    wide = tmp_path / "wide.csv"
    wide.write_text(",".join(["t", "u", "z"] + [f"c{k}" for k in range(1000)]) + "\n" + ",".join(["0"] * 1003) + "\n")
    with pytest.raises(sx.FileError, match=r"line 1: the header has 1003 columns; a record has at most 1000"):
        read_measured(wide)
    # second differences of white noise: the noise level back within a few per cent
    noisy = np.random.default_rng(0).normal(0.0, 2.0, 20000) + np.linspace(0.0, 1.0, 20000) ** 2
    assert noise_level(noisy) == pytest.approx(2.0, rel=0.03)


def _columns(**changes):
    t = np.arange(12) * TS
    cols = {"t": t, "u [V]": np.r_[np.zeros(4), np.ones(8)], "z": np.full(12, 0.1), "p_i": np.full(12, 4e5), "p_ii": np.full(12, 4e5)}
    cols.update(changes)
    return {k: v for k, v in cols.items() if v is not None}


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        (_columns(**{"u [V]": None}), "no command column 'u_0'"),
        (_columns(**{"z": None, "z [V]": np.ones(12)}), "column 'z [V]': unit 'V' is 'voltage', not length"),
        (_columns(**{"p_i": None, "p_i [psi2]": np.ones(12)}), "column 'p_i [psi2]': unknown unit 'psi2'"),
        (_columns(t=np.r_[np.arange(11) * TS, 0.02]), "column 't' is not equally spaced"),
        (_columns(z=np.r_[np.full(11, 0.1), np.nan]), "column 'z' holds the non-finite value nan at row 11"),
        ({"t": np.arange(12) * TS, "u_0": np.ones(12), "u_2": np.ones(12), "z_0": np.ones(12)}, "command column 'u_1' is missing"),
        ({"t": np.arange(12) * TS, "u_0": np.ones(12), "u_1": np.ones(12), "z_0": np.ones(12)}, "column 'z_1' is missing"),
    ],
)
def test_bad_records_name_the_column(columns, message):
    with pytest.raises(sx.ArgumentError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        read_measured(columns)


def test_bad_parameters_name_the_key_value_and_range(preset):
    columns = _columns()
    with pytest.raises(sx.ArgumentError, match=r"'friction\.columb' is not a real-valued parameter .* did you mean friction\.coulomb"):
        sx.identify(columns, preset, params=["friction.columb"])
    with pytest.raises(sx.ConfigError, match=r"friction\.viscous = 2e7: a finite value from 0 to 1e6 N"):
        sx.identify(columns, preset, params=["friction.viscous"], start={"friction.viscous": 2e7})
    with pytest.raises(sx.ArgumentError, match=r"'leg\.stroke' is not one of the fitted"):
        sx.identify(columns, preset, params=["friction.viscous"], noise={"leg.stroke": 1.0})
    # a bool is an int to Python, not a noise level
    with pytest.raises(sx.ArgumentError, match=r"noise\['z'\] = True: expected a finite value > 0"):
        sx.identify(columns, preset, params=["friction.viscous"], noise={"z": True})
    # 12 samples of z: 12 residuals for 9 parameters and the start state z, p_i, p_ii (12 values)
    nine = ["friction.viscous", "friction.coulomb", "friction.static_force", "pneumatic.valve.natural_frequency", "pneumatic.valve.damping"]
    nine += ["pneumatic.valve.discharge_coefficient", "pneumatic.valve.edge_diameter", "end_stops.stiffness", "end_stops.damping"]
    with pytest.raises(sx.ArgumentError, match=r"12 residuals \(samples x fitted columns\) for 12 fitted values \(9 parameters and 3 start-state values"):
        sx.identify(columns, preset, params=nine, outputs=["z"], noise={"z": 1e-6})
    eight = [k for k in nine if k != "friction.static_force"]
    assert sx.identify(columns, preset, params=eight, outputs=["z"], noise={"z": 1e-6}).samples == 12  # 12 > 11: fitted
    # z is measured from the chamber-I stop: a lead-in below it is the record's error, not the bench's
    lead_in = r"column 'z \[mm\]', rows 0 to 3 \(the lead-in.*mean z = -0\.002 m; expected from 0 to the stroke 0\.2 m"
    with pytest.raises(sx.ArgumentError, match=lead_in + r" \(z is the displacement from the chamber-I stop\)"):
        sx.identify(_columns(z=None, **{"z [mm]": np.full(12, -2.0)}), preset, params=["friction.viscous"], outputs=["z"], noise={"z": 1e-6})
    with pytest.raises(sx.ArgumentError, match=r"column 'u \[V\]' holds a command in V; the bench of config 'nanua-hydraulic' reads A"):
        sx.identify(columns, "nanua-hydraulic", params=["friction.viscous"])
    with pytest.raises(sx.ArgumentError, match=r"the bench has one actuator; the record has commands for 2 legs"):
        sx.identify(
            {"t": np.arange(12) * TS, "u_0": np.ones(12), "u_1": np.ones(12), "z_0": np.ones(12), "z_1": np.ones(12)}, preset, params=["friction.viscous"]
        )


def test_a_failed_trial_makes_the_optimiser_back_off(preset, viscous_only, monkeypatch, tmp_path):
    # the first trial that moves the viscous friction by more than 0.1 % (the optimiser's first
    # step; finite differences move it by 1e-6) fails as a non-physical state would
    run = BenchModel.run
    failed: list[float] = []

    def failing(self, config, values):
        if not failed and abs(values["friction.viscous"] / 40.0 - 1.0) > 1e-3:
            failed.append(values["friction.viscous"])
            raise sx.SimulationError(f"simulation: the bench run failed at t = 0.01 s: non-physical state (viscous {values['friction.viscous']:g})")
        return run(self, config, values)

    monkeypatch.setattr(BenchModel, "run", failing)
    fit = sx.identify(viscous_only, preset, params=["friction.viscous"])
    assert len(failed) == 1 and fit.failed_trials == 1 and fit.converged
    assert fit["friction.viscous"].covers(52.0) and not fit["friction.viscous"].covers(40.0)
    assert fit.to_dict()["failed_trials"] == 1 and "failed trials: 1 trial points" in fit.to_markdown()
    # a failure at the start values is still an error
    monkeypatch.setattr(BenchModel, "run", lambda self, config, values: (_ for _ in ()).throw(sx.SimulationError("simulation: failed at t = 0 s")))
    with pytest.raises(sx.SimulationError, match="failed at t = 0 s"):
        sx.identify(viscous_only, preset, params=["friction.viscous"])
    # the residual of a failed trial: finite and far above the start's
    assert math.isfinite(fit_module.FAILED_RESIDUAL) and fit_module.FAILED_RESIDUAL >= 1e3


def test_no_identifiable_parameter_reports_the_held_values(preset):
    # pressures only, from a full plant that never reaches an end stop: the stop stiffness is
    # the only fitted value (no start pose without z) and is not identifiable; what the report
    # gives is the residual at the held values, not the last fit round's
    truth = preset.replace({"friction.viscous": 50.0})
    columns, _ = _plant_record(truth, seed=4)
    columns = {k: v for k, v in columns.items() if not k.startswith("z_")}
    fit = sx.identify(columns, preset, plant="NMNPLV", params=["end_stops.stiffness"])
    assert fit.identified == [] and not fit["end_stops.stiffness"].identifiable and fit.initial_state == []
    r = np.concatenate([(c.start - c.measured) / c.noise for c in fit.channels])
    assert fit.samples == r.size == 151 * 12
    assert fit.residual_variance == pytest.approx(float(r @ r) / r.size, rel=1e-12)  # m - p with p = 0
    assert fit.message.startswith("no parameter is identifiable") and fit.rounds[-1]["fitted"] == []
    assert fit.config == preset


def test_cli_identify_writes_the_report(preset, bench_run, tmp_path, capsys):
    measured = _measured(bench_run, 2)
    path = tmp_path / "bench.csv"
    names = list(measured)
    np.savetxt(path, np.column_stack([measured[n] for n in names]), delimiter=",", header=",".join(names), comments="")
    out = tmp_path / "out"
    code = main(
        [
            "identify",
            str(path),
            "--preset",
            "hahn-map",
            "--params",
            "friction.viscous,friction.coulomb,pneumatic.valve.discharge_coefficient,pneumatic.valve.natural_frequency",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    report = json.loads((out / "fit.json").read_text())
    for entry in report["parameters"]:
        lo, hi = entry["interval"]
        assert lo <= _value(sx.load(out / "identified.toml"), entry["key"]) <= hi
    assert (out / "fit.png").stat().st_size > 1000 and "friction.coulomb" in (out / "fit.md").read_text()
    capsys.readouterr()
    code = main(["identify", str(path), "--params", "friction.coulomb", "--start", "friction.coulomb=-3", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "friction.coulomb = -3: a finite value from 0 to 1e6 N" in err[0]


def test_a_trial_too_steep_for_the_step_is_a_failed_trial(preset):
    # a fit's trial with three times the Coulomb force: the fit keeps the RK4 substeps of its
    # start config (the preset's 2; its step_check would raise them run by run, and the series
    # would jump with the count), at which the friction mode at rest would grow, so the trial
    # fails (as a diverging one does) and says which substeps it needs
    from servohex.identification.models import model_for
    from servohex.identification.record import read_measured

    columns, _ = _plant_record(preset, seed=5)
    model = model_for(preset, read_measured(columns), "NMNPLV", {})
    assert model.options["substeps"] == 2
    steep = preset.replace({"friction.coulomb": 90.0, "friction.static_force": 135.0})
    with pytest.raises(sx.SimulationError, match=r"RK4 substeps = 2 .* expected substeps >= 6") as caught:
        model.run(steep, {})
    assert isinstance(caught.value.__cause__, sx.UnstableStepError) and caught.value.__cause__.least == 6
    assert model.run(preset, {})["z"].shape == (151, 6)
    # a fit started from the steep config keeps its raised count
    assert model_for(steep, read_measured(columns), "NMNPLV", {}).options["substeps"] == 6


def test_a_bench_trial_too_steep_for_the_step_is_a_failed_trial(preset, bench_run):
    # the bench's step is fixed for the fit at the start config's; a trial with a hundred times
    # steeper friction at rest would grow its friction mode: a failed trial, naming the step
    from servohex.identification.models import model_for
    from servohex.identification.record import read_measured

    model = model_for(preset, read_measured(_measured(bench_run, 2)), "bench", {})
    steep = preset.replace({"friction.smoothing_velocity": 1e-5})
    with pytest.raises(sx.SimulationError, match=r"friction mode of the bench .* expected dt <=") as caught:
        model.run(steep, {})
    assert isinstance(caught.value.__cause__, sx.UnstableStepError)
