"""Bad ``gamma_levels`` / ``decision_steps`` / ``decision_reward`` / ``observe_mode`` arguments.

Every env that takes them (the walker envs and ``swarm_v0``) refuses each with a ``ValueError``
whose message matches: ``(kwargs, match)`` pairs for ``pytest.mark.parametrize``.
"""

BAD_DECISION_ARGUMENTS = [
    ({"gamma_levels": (3.0,)}, "at least two"),
    ({"gamma_levels": (0.0, 7.0)}, r"\[0, gamma_max"),
    ({"gamma_levels": (1.0, 1.0)}, "distinct"),
    ({"gamma_levels": (0.0, float("nan"))}, r"\[0, gamma_max"),
    ({"gamma_levels": "0,6"}, "sequence"),
    ({"gamma_levels": (0.0, 6.0), "nudges": True}, "does not combine with nudges"),
    ({"decision_steps": 0}, "decision_steps"),
    ({"decision_steps": 2.0}, "decision_steps"),
    ({"decision_steps": True}, "decision_steps"),
    ({"decision_reward": "max"}, "decision_reward"),
    ({"observe_mode": 1}, "observe_mode"),
]
