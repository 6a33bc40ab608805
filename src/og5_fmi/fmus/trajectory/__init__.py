"""The trajectory source FMUs: ``Og5TrajectoryNative`` (:mod:`~og5_fmi.fmus.trajectory.native`;
``og5_trajectory_fmu.c``: its hooks) and the pythonfmu ``Og5Trajectory``
(:mod:`~og5_fmi.fmus.trajectory.pythonfmu`, loaded in every instance: this package imports
nothing on its own; :mod:`~og5_fmi.fmus.trajectory.pythonfmu_build`: its build)."""

__all__: list[str] = []
