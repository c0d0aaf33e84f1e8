"""rprkin: robot-arm kinematics and animation.

All parameters are in SI units: metres and radians (seconds for time).
Joint vectors are in chain order, base to tip; poses are C-ordered (4, 4)
homogeneous transforms; batches are (N, dof) in and (N, 3) or (N, 4, 4) out.
Every invalid input raises an exception that subclasses ValueError
(KinematicsError and its subclasses) naming what, which, the value and the bound.

>>> import rprkin
>>> arm = rprkin.Rpr()
>>> c = arm.fk([0.0, 1.0, 0.0])
>>> [round(float(v), 6) for v in c]
[1.5, 0.0, 1.5]
>>> [round(float(v), 6) for v in arm.ik(c)]
[0.0, 1.0, 0.0]
"""

from ._rprkin import (
    Arm4,
    JointLimitError,
    KinematicsError,
    LiveServer,
    NotConvergedError,
    RenderError,
    Rpr,
    SerialChain,
    Trajectory,
    UnreachableError,
    UrdfError,
    __version__,
    cartesian_trajectory,
    gcode_trajectory,
    joint_trajectory,
    plot_joints,
    record_mcap,
    render,
    serve,
)

__all__ = [
    "Arm4",
    "JointLimitError",
    "KinematicsError",
    "LiveServer",
    "NotConvergedError",
    "RenderError",
    "Rpr",
    "SerialChain",
    "Trajectory",
    "UnreachableError",
    "UrdfError",
    "__version__",
    "cartesian_trajectory",
    "gcode_trajectory",
    "joint_trajectory",
    "plot_joints",
    "record_mcap",
    "render",
    "serve",
]
