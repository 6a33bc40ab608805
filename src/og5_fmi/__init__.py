"""og5-fmi: the Orthoglide 5-axis as an engineering tool.

Kinematics and exact rigid-body inverse dynamics of the Orthoglide 5-axis (a translating
3-axis Orthoglide carrying a 2-dof parallel spherical wrist), packaged as FMI 2.0
co-simulation FMUs, coupled to python-control drive models, and used for motor sizing.

Modules (one concept each): :mod:`~og5_fmi.params` (machine parameters from TOML),
:mod:`~og5_fmi.trajectory` (test paths and motion laws), :mod:`~og5_fmi.kinematics`,
:mod:`~og5_fmi.dynamics`, :mod:`~og5_fmi.newton_euler` (the independent reference route),
:mod:`~og5_fmi.cli`.
"""

from og5_fmi.errors import Og5Error

__version__ = "0.1.0"
__all__ = ["Og5Error", "__version__"]
