import pickle

from cilia_envs.errors import DependencyNotInstalled, OutputLocked, SimulationDiverged


def test_errors_survive_pickling_as_from_a_worker_process():
    err = pickle.loads(pickle.dumps(SimulationDiverged(3, 120, "M=2.83")))
    assert (err.system, err.step, err.details) == (3, 120, "M=2.83")
    assert "system 3 at step 120" in str(err)
    missing = pickle.loads(pickle.dumps(DependencyNotInstalled("torch", "rl")))
    assert (missing.package, missing.extra) == ("torch", "rl")


def test_output_locked_names_the_holder_and_survives_pickling():
    started = "2026-12-24T03:40:47+00:00"
    err = pickle.loads(pickle.dumps(OutputLocked("runs/x", 4242, "node1", started)))
    assert (err.path, err.pid, err.host, err.started) == ("runs/x", 4242, "node1", started)
    assert "runs/x is in use by another sweep (PID 4242 on node1, started 2026-12-24T03" in str(err)
    assert "holder unknown" in str(OutputLocked("runs/x"))
