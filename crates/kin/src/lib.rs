#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

// First: the `simd_dispatch!` macro is used by the modules after it.
#[macro_use]
mod simd;
mod arm4;
mod chain;
mod closed;
mod dh;
mod error;
mod frames;
mod joint;
mod model;
mod numeric;
mod rpr;
mod trajectory;
mod trig;
mod urdf_in;
mod urdf_out;
mod visual;

pub use arm4::{Arm4, Arm4Dimensions};
pub use chain::{MimicJoint, SerialChain};
pub use closed::{ClosedFormTolerances, IkSolution, IkSolutions};
pub use dh::{DhConvention, DhParams};
pub use error::{
    KinError, LimitViolation, MAX_LISTED, MAX_NAME_CHARS, Result, brief, name_list, parse_choice,
};
pub use frames::{Axes, Reference, frame_jacobian, jacobian_in, manipulability, reframe};
pub use joint::{DisplayUnit, Joint, JointKind, JointLimits, Unit, validate_joints, wrap_to_pi};
pub use model::{IkSolutionSet, JointPlacement, Kinematics, Parameter, WorkspaceEnvelope};
pub use numeric::{
    ERROR_DAMPING, IkTarget, NumericIkOptions, NumericIkSolution, RIGID_TOLERANCE,
    check_numeric_request, solve_numeric,
};
pub use rpr::{Rpr, RprDimensions};
pub use trajectory::{
    JOIN_TOLERANCE, Profile, ProfileKind, Timing, Trajectory, cartesian_trajectory, derivative,
    joint_trajectory, path_trajectory, pose_at, pose_trajectory, trapezoid_duration,
    validate_trajectory, via_trajectory,
};
pub use urdf_in::{MAX_URDF_BYTES, read_urdf_file};
pub use visual::{LinkVisual, PALETTE, Shape};

pub use nalgebra;
