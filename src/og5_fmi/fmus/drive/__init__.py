"""``Og5Drive``: one axis drive as an FMU (:mod:`~og5_fmi.fmus.drive.native`: variables,
spec and build; :mod:`~og5_fmi.fmus.drive.values`: the parameter and start values of an
in-process, tuned :class:`~og5_fmi.drive.axis.AxisDrive`; ``og5_drive_fmu.c``: its hooks)."""

__all__: list[str] = []
