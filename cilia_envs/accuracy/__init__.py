"""Work–precision studies: bias against wall-clock time for every scheme of every scene.

``cilia-envs accuracy SCENE`` runs :func:`~cilia_envs.accuracy.study.run_study`. The pieces:
:mod:`.estimates` (standard error, order fit, Richardson, bias), :mod:`.scenes` (one run of a
scheme at one step, reduced by the package's statistics), :mod:`.checkpoint` (finished runs
kept on disk, so a long study resumes) and :mod:`.study` (the ladder, the JSON, the table and
the figure). ``docs/accuracy.md`` shows the measured studies.
"""
