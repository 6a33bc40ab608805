"""``Og5InverseDynamicsJoint``: the mechanism in joint space
(:mod:`~og5_fmi.fmus.joint.native`: spec and build; ``og5_joint_fmu.c``: its hooks)."""

__all__: list[str] = []
