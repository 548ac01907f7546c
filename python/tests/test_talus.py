"""The Python package against the command line: the same results for the
same case, state arrays that are views of the simulation and see it change,
writable velocities and stress checked for shape and dtype, errors for bad
input, resume from a checkpoint, field rasters with their georeference, and
members of a sweep run in parallel by concurrent.futures and dask."""

import concurrent.futures
import multiprocessing
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import talus

ROOT = Path(__file__).resolve().parents[2]
BUI = ROOT / "cases" / "bui2008.toml"
FRANK = ROOT / "cases" / "frank_slide.toml"
# The coarse Bui case: 200 particles, 0.05 s (a few hundred steps).
COARSE = {"resolution.dx": 0.01, "time.end": 0.05, "time.output_interval": 0.025, "output.frames": "none"}


def talus_bin() -> Path:
    """The command line built by `cargo build --release` (or TALUS_BIN)."""
    path = Path(os.environ.get("TALUS_BIN", ROOT / "target" / "release" / "talus"))
    assert path.is_file(), f"{path}: build the command line first (cargo build --release) or set TALUS_BIN"
    return path


def cli(*args: str) -> None:
    subprocess.run([str(talus_bin()), *args], cwd=ROOT, check=True, capture_output=True)


def sets(overrides):
    out = []
    for k, v in overrides.items():
        out += ["--set", f"{k}={talus._toml_value(v)}"]
    return out


def test_run_is_the_command_lines(tmp_path):
    cli("run", str(BUI), "--quiet", "--out", str(tmp_path / "cli"), *sets(COARSE))
    run = talus.run(BUI, tmp_path / "py", overrides=COARSE)
    assert run.status == "completed"
    for name in ["final.csv", "series.csv"]:
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "py" / name).read_bytes(), name
    cli_run = talus.open_run(tmp_path / "cli")
    assert cli_run.summary["headline"] == run.summary["headline"]
    assert cli_run.summary["steps"] == run.summary["steps"]
    assert run.series["t"][-1] == pytest.approx(0.05)
    assert (run.final["kind"] == "soil").sum() == run.summary["particles"]["soil"]
    assert run.report == tmp_path / "py" / "report.html"
    # COARSE writes no frames: nothing to animate.
    assert run.animation is None
    assert run.report.read_text().startswith("<!DOCTYPE html>")


def test_animation_and_report_are_redrawn_from_python(tmp_path):
    frames = {**COARSE, "output.frames": "vtu"}
    run = talus.run(BUI, tmp_path / "run", overrides=frames)
    first = run.animation.read_bytes()
    again = run.animate(quantity="strain", fps=5)
    assert again == run.animation and again.read_bytes() != first
    assert run.write_report() == run.report
    with pytest.raises(ValueError, match="quantity"):
        run.animate(quantity="colour")
    with pytest.raises(RuntimeError, match="3D field runs"):
        run.animate(quantity="depth")


def test_run_on_the_gpu_is_the_command_lines(tmp_path):
    # On the device (Mesa's software one where there is no GPU): the same
    # bytes as `talus run --device gpu`, and a clear error for a bad name.
    cli("run", str(BUI), "--quiet", "--device", "gpu", "--out", str(tmp_path / "cli"), *sets(COARSE))
    run = talus.run(BUI, tmp_path / "py", overrides=COARSE, device="gpu")
    assert run.summary["device"].startswith("gpu: ")
    assert (tmp_path / "cli" / "final.csv").read_bytes() == (tmp_path / "py" / "final.csv").read_bytes()
    with pytest.raises(ValueError, match="device"):
        talus.run(BUI, tmp_path / "bad", overrides=COARSE, device="tpu")


def test_a_simulation_on_the_gpu_steps_as_on_the_cpu():
    # The stepping interface takes the device as the command line does: the
    # same steps within the round-off of the sums' order, and a velocity set
    # from Python reaches the device's next step. Not particle by particle
    # in velocity: after 20 steps the column's free face holds particles at
    # zero stress to round-off (+-1e-15 Pa), and the push compresses them
    # through the cone's apex, whose branch that round-off's sign picks
    # (7 of 200 particles then differ by up to 1.5e-6 m/s, 1.2 Pa).
    case = talus.Case.load(BUI, COARSE)
    cpu, gpu = case.simulation(), case.simulation(device="gpu")
    assert cpu.device == "cpu" and gpu.device.startswith("gpu: ")
    for sim in (cpu, gpu):
        sim.step(20)
        sim.velocities[:, 0] = 0.5
        sim.step(1)
    assert gpu.time == pytest.approx(cpu.time, rel=1e-12)
    assert np.allclose(gpu.positions, cpu.positions, rtol=0, atol=1e-9)
    assert gpu.velocities[:, 0].mean() == pytest.approx(cpu.velocities[:, 0].mean(), abs=1e-7)
    assert np.median(np.abs(gpu.velocities - cpu.velocities)) < 1e-12
    with pytest.raises(ValueError, match="device"):
        case.simulation(device="tpu")


def test_simulation_state_is_the_command_lines(tmp_path):
    # Output only at the end, so that the CLI's steps land where sim.run's do.
    overrides = dict(COARSE, **{"time.output_interval": 0.05})
    cli("run", str(BUI), "--quiet", "--out", str(tmp_path / "cli"), *sets(overrides))
    sim = talus.Case.load(BUI, overrides).simulation()
    sim.run(until=0.05)
    final = talus.open_run(tmp_path / "cli").final
    soil = final["kind"] == "soil"
    assert sim.time == pytest.approx(0.05, abs=1e-15)
    assert np.array_equal(sim.positions[:, 0], final["x"][soil])
    assert np.array_equal(sim.positions[:, 1], final["z"][soil])
    assert np.array_equal(sim.velocities[:, 1], final["vz"][soil])
    assert np.array_equal(sim.density, final["rho"][soil])
    assert np.array_equal(sim.pressure, final["p"][soil])
    for k, name in enumerate(["sxx", "syy", "szz", "sxy", "sxz", "syz"]):
        assert np.array_equal(sim.stress[:, k], final[name][soil]), name
    assert np.array_equal(sim.plastic_strain, final["adps"][soil])


def test_views_see_the_state_change_and_check_writes():
    case = talus.Case.load(BUI, COARSE)
    sim = case.simulation()
    assert len(sim) == 200 and sim.dimension == 2 and sim.positions.shape == (200, 2)
    x = sim.positions
    before = x.copy()
    sim.step(20)
    assert sim.steps == 20
    assert sim.positions is x, "a new array instead of the same view"
    assert not np.array_equal(x, before), "the view did not see the steps"
    assert np.array_equal(sim.ids, np.arange(200))
    with pytest.raises(ValueError):
        x[0, 0] = 1.0  # read-only
    # Velocities and stress are taken in before the next step.
    sim.velocities[:, 0] = 0.5
    x0 = x[:, 0].copy()
    sim.step(1)
    moved = (x[:, 0] - x0).mean()
    assert moved == pytest.approx(0.5 * sim.dt, rel=0.2), moved
    sim.stress = np.zeros((200, 6))
    assert np.all(sim.stress == 0.0)
    with pytest.raises(ValueError, match="shape"):
        sim.velocities = np.zeros((3, 2))
    with pytest.raises(ValueError, match="dtype"):
        sim.velocities = np.full((200, 2), "a")
    with pytest.raises(ValueError, match="NaN"):
        sim.stress = np.full((200, 6), np.nan)
    with pytest.raises(ValueError, match="finite"):
        sim.run(until=float("inf"))


def test_ctrl_c_stops_at_the_end_of_a_step():
    # The child restores Python's SIGINT handler: started from a job that
    # ignores SIGINT (a background job of a non-interactive shell), it would
    # inherit the ignore, Python would install no handler, and the run would
    # never see the signal.
    script = (
        "import signal\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "import talus\n"
        f"sim = talus.Case.load({str(BUI)!r}, {{'resolution.dx': 0.01}}).simulation()\n"
        "print('started', flush=True)\n"
        "try:\n"
        "    sim.run(until=50.0)\n"
        "except KeyboardInterrupt:\n"
        "    print('stopped', sim.time, sim.steps, sim.positions.shape, flush=True)\n"
    )
    import signal
    import time

    p = subprocess.Popen(["python3", "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.5)
    # Send it again until the process ends (at most five times), should one
    # be missed.
    for _ in range(5):
        p.send_signal(signal.SIGINT)
        try:
            out, err = p.communicate(timeout=6)
            break
        except subprocess.TimeoutExpired:
            continue
    else:
        p.kill()
        out, err = p.communicate()
    assert p.returncode == 0, err
    word, t, steps, *_ = out.split()
    assert word == "stopped" and 0 < float(t) < 50.0 and int(steps) > 0, out


def test_bad_input_raises_one_line_errors(tmp_path):
    with pytest.raises(talus.CaseError) as e:
        talus.Case.load(BUI, {"material.poisson_ratio": 0.7})
    message = str(e.value)
    assert "bui2008.toml" in message and "material.poisson_ratio" in message and "\n" not in message
    with pytest.raises(talus.CaseError, match="no_such_key"):
        talus.Case.load(BUI, {"material.no_such_key": 1})
    with pytest.raises(talus.CaseError, match="cannot read"):
        talus.Case.load(tmp_path / "missing.toml")
    with pytest.raises(TypeError):
        talus.Case.load(BUI, {"time.end": object()})
    with pytest.raises(FileNotFoundError):
        talus.open_run(tmp_path)
    with pytest.raises(RuntimeError, match="checkpoint"):
        talus.resume(tmp_path)


def test_resume_from_a_checkpoint(tmp_path):
    overrides = dict(COARSE, **{"time.output_interval": 0.05})
    run = talus.run(BUI, tmp_path / "run", overrides=overrides)
    assert run.has_checkpoint
    sim = talus.resume(tmp_path / "run")
    soil = run.final["kind"] == "soil"
    assert sim.time == pytest.approx(0.05, abs=1e-15)
    assert sim.steps == run.summary["steps"]
    assert np.array_equal(sim.positions[:, 0], run.final["x"][soil])
    # It goes on from there exactly as a simulation that never stopped.
    fresh = talus.Case.load(BUI, overrides).simulation()
    fresh.run(until=0.05)
    sim.step(5)
    fresh.step(5)
    assert np.array_equal(sim.positions, fresh.positions)


def test_check_and_field_rasters(tmp_path):
    facts = talus.Case.load(BUI, COARSE).check()
    assert facts["soil_particles"] == 200 and facts["steps"] > 10
    assert "erodible_layer_spacings" not in facts
    # A layer of two spacings: at rest it holds; built with the case's
    # geostatic stress it is too thin to hold on a slope (plan::RESOLVED_LAYER).
    layer = talus.Case.load(BUI, dict(COARSE, **{"erodible.thickness": 0.02})).check()
    assert layer["erodible_layer_spacings"] == 2 and "erodible_share_too_thin" not in layer
    geostatic = dict(COARSE, **{"erodible.thickness": 0.02, "erodible.stress": "initial_stress"})
    assert talus.Case.load(BUI, geostatic).check()["erodible_share_too_thin"] == 1.0
    assert layer["erodible_volume_in_particles"] == pytest.approx(0.02 * 0.6, rel=1e-4)  # at the density after four steps
    # The Voellmy law with a pore pressure ratio, as a practitioner sets it.
    voellmy = {"law": "voellmy", "mu": 0.1, "xi": 500.0, "pore_pressure_ratio": 0.2}
    frank = {"resolution.dx": 40.0, "time.end": 4.0, "output.frames": "none",
             "boundary.friction": voellmy}
    case = talus.Case.load(FRANK, frank)
    assert case.settings["boundary"]["friction"] == voellmy
    with pytest.raises(talus.CaseError, match="boundary.friction.xi"):
        talus.Case.load(FRANK, dict(frank, **{"boundary.friction": dict(voellmy, xi=0.0)}))
    run = talus.run(FRANK, tmp_path / "frank", overrides=frank)
    rasters = run.rasters
    assert set(rasters) >= {"deposit_thickness", "max_depth", "max_pressure", "release_thickness"}
    assert np.nanmax(rasters["max_pressure"].values) > 0.0
    r = rasters["max_depth"]
    assert r.values.shape == (201, 201)
    assert r.transform == (20.0, 0.0, 20.0, 0.0, -20.0, 20.0 + 201 * 20.0)
    assert r.crs is None  # ESRI ASCII carries no CRS
    text = np.loadtxt(tmp_path / "frank" / "max_depth.asc", skiprows=6)
    assert np.array_equal(np.where(text == -9999, np.nan, text), r.values, equal_nan=True)
    cell = r.transform[0] ** 2
    volume = np.nansum(rasters["deposit_thickness"].values) * cell
    assert volume == pytest.approx(run.summary["field"]["deposit_volume_m3"], rel=0.01)


# Members of a sweep: paths and overrides in, Run objects out (both pickle).
MEMBERS = [dict(COARSE, **{"material.kinematic_viscosity": nu}) for nu in (2e-4, 8e-4)]


def check_members(runs):
    assert [r.status for r in runs] == ["completed", "completed"]
    fronts = [r.summary["headline"]["front_m"] for r in runs]
    assert all(f > 0.2 for f in fronts)


def test_members_with_concurrent_futures(tmp_path):
    # Spawned, not forked: a fork of a process whose solver threads have
    # started has none of them, and its first parallel step would wait forever.
    spawn = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=spawn) as pool:
        futures = [pool.submit(talus.run, str(BUI), str(tmp_path / f"m{k}"), m) for k, m in enumerate(MEMBERS)]
        check_members([f.result() for f in futures])


def test_members_with_dask(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            futures = [client.submit(talus.run, str(BUI), str(tmp_path / f"m{k}"), m, pure=False) for k, m in enumerate(MEMBERS)]
            check_members(client.gather(futures))


def test_the_example_notebook_runs(monkeypatch):
    """Every code cell of examples/talus_from_python.ipynb, in order (its
    outputs go to out/notebook/)."""
    pytest.importorskip("matplotlib")
    import json

    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(ROOT / "examples")
    notebook = json.loads((ROOT / "examples" / "talus_from_python.ipynb").read_text())
    scope = {}
    for cell in notebook["cells"]:
        if cell["cell_type"] == "code":
            exec(compile("".join(cell["source"]), "talus_from_python.ipynb", "exec"), scope)
    out = ROOT / "out" / "notebook"
    assert (out / "bui_deposit.png").stat().st_size > 10_000
    assert (out / "frank_max_depth.png").stat().st_size > 10_000
    assert scope["frank"].status == "completed"
