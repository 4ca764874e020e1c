"""Pure numerics: designs, the rigid active-solid model, boundaries, stepping schemes.

Nothing in this package imports gymnasium, pettingzoo, torch or matplotlib. Kernels are numba
functions over plain arrays with a leading batch axis; they draw random numbers only from the
per-system generator state passed to them (:mod:`cilia_envs.physics.rng`), and each scene
compiles its own copy of them (:func:`cilia_envs.physics.kernels.compiled_kernel`, through
:mod:`cilia_envs.physics.specialise`), so a cold start types only the code the scene runs.
"""
