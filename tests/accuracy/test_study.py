import json
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from cilia_envs.accuracy.scenes import Run
from cilia_envs.accuracy.study import (
    SIZES,
    StudySize,
    format_study,
    markdown_study,
    plot_study,
    run_study,
)


def exact_discrete_variance(scheme: str, h: float) -> float:
    """Stationary <x^2> of dx = -x dt + sqrt(2) dW stepped by Euler–Maruyama or Heun.

    Both are linear maps x' = a x + b sqrt(2 h) xi: Euler a = 1 - h, b = 1; Heun
    a = 1 - h + h^2 / 2, b = 1 - h / 2; the fixed point of var' = a^2 var + 2 h b^2 is
    2 h b^2 / (1 - a^2). The continuum value is 1.
    """
    a, b = (1 - h, 1.0) if scheme == "euler" else (1 - h + h * h / 2, 1 - h / 2)
    return 2 * h * b * b / (1 - a * a)


@dataclass(frozen=True)
class OrnsteinUhlenbeck:
    """A scene with a known answer: <x^2> of an OU process, 200 paths per group, x0 = 0."""

    name: str = "ou"
    schemes: ClassVar[dict[str, float]] = {"euler": 1.0, "heun": 2.0}
    observables = ("x2",)
    categorical = ()
    paths: int = 200

    def parameters(self) -> dict:
        return {"paths": self.paths}

    def run(self, scheme, dt, systems, duration, seed):
        rng = np.random.default_rng(seed)
        x = np.zeros((systems, self.paths))
        burn, n = round(5.0 / dt), round(duration / dt)
        acc = np.zeros_like(x)
        for k in range(burn + n):
            dw = math.sqrt(2 * dt) * rng.standard_normal(x.shape)
            pred = x - dt * x + dw
            x = pred if scheme == "euler" else x - 0.5 * dt * (x + pred) + dw
            if k >= burn:
                acc += x * x
        per_group = (acc / n).mean(axis=1)
        return Run({"x2": list(per_group)}, {"x2": float(per_group.mean())}, {}, 1e-3 / dt)


def test_the_bias_of_a_scalar_sde_matches_its_exact_discrete_bias():
    size = StudySize((0.2, 0.1, 0.05), systems=10, duration=40.0)
    result = run_study(OrnsteinUhlenbeck(), size, seed=3)
    euler, heun = result["schemes"]
    ref = euler["reference"]["x2"]
    assert ref["method"] == "richardson", ref["note"]
    assert ref["fitted_order"] == pytest.approx(1.0, abs=0.5)
    assert abs(ref["value"] - 1.0) < 4 * ref["error"] + 2e-3  # Richardson leaves O(h^2)
    for scheme in (euler, heun):
        for step in scheme["steps"]:
            o = step["observables"]["x2"]
            exact = exact_discrete_variance(scheme["scheme"], step["dt"]) - 1.0
            if step["dt"] != size.dts[-1] or scheme["reference"]["x2"]["method"] == "richardson":
                assert abs(o["bias"] - exact) < 4 * o["bias_error"] + 2e-3
    # the resolved Euler bias halves with the step (weak order 1)
    b = [s["observables"]["x2"]["bias"] for s in euler["steps"]]
    assert b[0] / b[1] == pytest.approx(2.0, rel=0.3)
    assert (
        euler["steps"][0]["observables"]["x2"]["bias"]
        > 2 * euler["steps"][0]["observables"]["x2"]["bias_error"]
    )
    assert format_study(result).splitlines()[6].endswith(" *")  # the first Euler row: resolved
    table = markdown_study(result).splitlines()
    assert table[2] == "| dt | wall s | x2 |"
    assert table[4].startswith("| 0.2 | ")
    assert "<br>**" in table[4]
    assert "- x2: reference" in markdown_study(result)
    assert "richardson" in table[8]


def test_the_json_has_the_documented_keys_per_scheme_and_step():
    result = run_study(OrnsteinUhlenbeck(paths=20), StudySize((0.2, 0.1), 3, 5.0))
    json.dumps(result)  # JSON-able
    assert [s["scheme"] for s in result["schemes"]] == ["euler", "heun"]
    for scheme in result["schemes"]:
        assert set(scheme["reference"]["x2"]) >= {"value", "error", "method", "note"}
        for step in scheme["steps"]:
            assert {"dt", "wall_seconds", "observables"} <= set(step)
            assert set(step["observables"]["x2"]) == {"value", "stat_error", "bias", "bias_error"}
    text = format_study(result)
    assert "== euler (expected weak order 1)" in text
    assert "x2" in text


def test_a_diverged_step_is_kept_and_reported_not_turned_into_nan():
    class Diverging(OrnsteinUhlenbeck):
        def run(self, scheme, dt, systems, duration, seed):
            if dt > 0.15:
                return Run({}, {}, {}, math.nan, diverged=True, message="blew up")
            return super().run(scheme, dt, systems, duration, seed)

    result = run_study(Diverging(paths=20), StudySize((0.2, 0.1, 0.05), 3, 5.0), schemes=["euler"])
    first = result["schemes"][0]["steps"][0]
    assert first["diverged"]
    assert first["message"] == "blew up"
    assert first["wall_seconds"] is None
    assert first["observables"]["x2"] == dict.fromkeys(
        ("value", "stat_error", "bias", "bias_error")
    )
    assert "diverged: blew up" in format_study(result)


def test_the_plot_is_written(tmp_path):
    result = run_study(OrnsteinUhlenbeck(paths=20), StudySize((0.2, 0.1), 3, 5.0))
    path = plot_study(result, tmp_path / "ou.png")
    assert path.stat().st_size > 1000


def test_sizes_and_schemes_are_validated():
    assert set(SIZES) == {"track", "track-bidirectional", "arena", "swarm", "cilium"}
    with pytest.raises(ValueError, match="decrease strictly"):
        StudySize((0.01, 0.02), 2, 1.0)
    with pytest.raises(ValueError, match="systems must be an integer >= 2"):
        StudySize((0.02, 0.01), 1, 1.0)
    with pytest.raises(ValueError, match="schemes must be among"):
        run_study(OrnsteinUhlenbeck(), StudySize((0.2, 0.1), 2, 1.0), schemes=["rk4"])
    with pytest.raises(ValueError, match="size must be"):
        run_study(OrnsteinUhlenbeck(), "smoke")


@pytest.mark.parametrize("dts", [(0.01,), (0.01, 0.01), ()])
def test_a_ladder_needs_two_distinct_steps(dts):
    # one step would be its own reference: every bias 0, whatever the scheme's error
    with pytest.raises(ValueError, match=r"^dts must (hold at least two|decrease strictly|be)"):
        StudySize(dts, 2, 1.0)
    if len(dts) == 1:
        with pytest.raises(ValueError, match="at least two steps, coarse to fine"):
            StudySize(dts, 2, 1.0)


def test_the_study_cites_the_version_commit_and_a_fingerprint_of_its_configuration():
    import cilia_envs
    from cilia_envs.run_info import config_fingerprint, git_commit

    size = StudySize((0.2, 0.1), 3, 5.0)
    result = run_study(OrnsteinUhlenbeck(paths=20), size, schemes=["euler"])
    assert result["cilia_envs_version"] == cilia_envs.__version__
    assert result["git_commit"] == git_commit()
    config = {k: result[k] for k in ("scene", "parameters", "size", "seed")}
    config |= {"order_tolerance": result["order_tolerance"]}
    config |= {"resolved_sigmas": result["resolved_sigmas"], "schemes": ["euler"]}
    assert result["config_fingerprint"] == config_fingerprint(config)
    changes = [
        {"seed": 1},
        {"schemes": ["heun"]},
        {"size": StudySize((0.2, 0.1), 3, 6.0)},
        {"scene": OrnsteinUhlenbeck(paths=21)},
    ]
    base = {"scene": OrnsteinUhlenbeck(paths=20), "size": size, "schemes": ["euler"]}
    for change in changes:
        args = {**base, **change}
        other = run_study(args.pop("scene"), args.pop("size"), **args)
        assert other["config_fingerprint"] != result["config_fingerprint"], change
