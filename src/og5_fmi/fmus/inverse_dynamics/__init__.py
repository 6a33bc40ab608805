"""The inverse-dynamics FMUs of the one model: ``Og5InverseDynamicsNative`` and its pythonfmu
export ``Og5InverseDynamics``.

:mod:`~og5_fmi.fmus.inverse_dynamics.native` (the native spec and build, the ctypes model
library), :mod:`~og5_fmi.fmus.inverse_dynamics.pythonfmu` (the pythonfmu class, loaded in
every instance: this package imports nothing on its own),
:mod:`~og5_fmi.fmus.inverse_dynamics.pythonfmu_build` (its build). The C of this folder
(package data): ``og5_inverse_fmu.c`` (the hooks) and ``og5_checks.c``/``og5_checks.h``
(the input and parameter checks, also the joint-space FMU's).
"""

__all__: list[str] = []
