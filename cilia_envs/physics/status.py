"""The status a caller gives a system to hold it through one kernel call.

Every engine kernel (the rigid active solid's, :mod:`cilia_envs.physics.kernels`; the single
cilium's, :mod:`cilia_envs.physics.cilium.kernels`) keeps a ``(B,)`` int64 ``status`` per
system: 0 while healthy, a positive code once it has diverged (it then stops advancing). A
system given :data:`HELD` before a call is not advanced by it: its state, noise generator row,
records and status are left as they are, and the caller puts its status back to 0 afterwards.
The envs hold the sub-envs their vector env's next-step autoreset has just reset, and those
that ended earlier in a decision.
"""

#: The status of a system held for one call (negative: never a divergence code).
HELD = -1
