import pickle

from cilia_envs.errors import DependencyNotInstalled, SimulationDiverged


def test_errors_survive_pickling_as_from_a_worker_process():
    err = pickle.loads(pickle.dumps(SimulationDiverged(3, 120, "M=2.83")))
    assert (err.system, err.step, err.details) == (3, 120, "M=2.83")
    assert "system 3 at step 120" in str(err)
    missing = pickle.loads(pickle.dumps(DependencyNotInstalled("torch", "rl")))
    assert (missing.package, missing.extra) == ("torch", "rl")
