//! A third arm defined outside the kinematics crate — a two-link planar arm
//! implementing `Kinematics` and nothing else — planned, rendered and
//! recorded through `rprkin-app` with no change to any other file: what
//! "embed the crate in other Rust robots" means.

#![allow(clippy::panic, clippy::unwrap_used)] // test helpers fail loudly

use rprkin_app::{Motion, MotionRequest, OutputRequest, PathKind, Robot, animate, plan};
use rprkin_kin::nalgebra::{Isometry3, Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};
use rprkin_kin::{IkTarget, Joint, JointKind, JointLimits, Kinematics, LinkVisual};

/// Two revolute joints about z, links `l1` and `l2` in the xy plane (metres).
struct Planar2 {
    l1: f64,
    l2: f64,
    joints: Vec<Joint>,
    links: Vec<String>,
    boxes: Vec<LinkVisual>,
}

impl Planar2 {
    fn new(l1: f64, l2: f64) -> Self {
        let lim = JointLimits::new("j", -3.0, 3.0).unwrap();
        Planar2 {
            l1,
            l2,
            joints: vec![
                Joint::new("shoulder", JointKind::Revolute, lim),
                Joint::new("elbow", JointKind::Revolute, lim),
            ],
            links: ["base", "upper", "fore", "tool"].map(String::from).to_vec(),
            boxes: vec![
                LinkVisual::new_box(
                    1,
                    [0.5 * l1, 0.0, 0.0],
                    [l1, 0.08, 0.08],
                    [0.2, 0.45, 0.8, 1.0],
                ),
                LinkVisual::new_box(
                    2,
                    [0.5 * l2, 0.0, 0.0],
                    [l2, 0.06, 0.06],
                    [0.95, 0.55, 0.15, 1.0],
                ),
            ],
        }
    }
}

fn rz(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
}

impl Kinematics for Planar2 {
    fn name(&self) -> &str {
        "planar2"
    }
    fn joints(&self) -> &[Joint] {
        &self.joints
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_visuals(&self) -> &[LinkVisual] {
        &self.boxes
    }
    fn fk_pose_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        *self.fk_frames_unchecked(q).last().unwrap()
    }
    fn fk_frames_unchecked(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let base = Isometry3::identity();
        let upper = Isometry3::from_parts(Translation3::identity(), rz(q[0]));
        let fore = upper * Isometry3::from_parts(Translation3::new(self.l1, 0.0, 0.0), rz(q[1]));
        let tool = fore * Isometry3::translation(self.l2, 0.0, 0.0);
        vec![base, upper, fore, tool]
    }
    fn jacobian_unchecked(&self, q: &[f64]) -> Matrix6xX<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (l1, l2) = (self.l1, self.l2);
        Matrix6xX::from_column_slice(&[
            -(l1 * s1 + l2 * s12),
            l1 * c1 + l2 * c12,
            0.0,
            0.0,
            0.0,
            1.0,
            -l2 * s12,
            l2 * c12,
            0.0,
            0.0,
            0.0,
            1.0,
        ])
    }
}

fn robot() -> Robot {
    Robot::new(Planar2::new(1.0, 0.8))
}

#[test]
fn a_planar_arm_solves_ik_through_the_trait_default() {
    let arm = Planar2::new(1.0, 0.8);
    let target = Point3::new(0.9, 0.9, 0.0);
    let set = arm
        .ik_solutions(&IkTarget::Position(target), &[0.3, 0.5])
        .unwrap();
    assert!(!set.closed_form && set.solutions.len() == 1);
    assert!((arm.fk(set.nearest_solution()).unwrap() - target).norm() < 1e-9);
    // A pitch is not something this arm takes.
    let e = arm
        .ik_solutions(&IkTarget::point(target, Some(0.1)), &[0.3, 0.5])
        .unwrap_err();
    assert!(e.to_string().contains("\"planar2\""), "{e}");
}

#[test]
fn a_planar_arm_plans_a_straight_tool_line() {
    let robot = robot();
    let mut req = MotionRequest::new(Motion::inverse([1.2, 0.5, 0.0], [0.3, 1.4, 0.0], None));
    req.path = PathKind::Cartesian;
    req.timing.frames = Some(21);
    let plan = plan(&robot, &req).unwrap();
    let (a, b) = (Point3::new(1.2, 0.5, 0.0), Point3::new(0.3, 1.4, 0.0));
    let dir = (b - a).normalize();
    for p in plan.trajectory.points(robot.model()) {
        let off = (p - a) - dir * (p - a).dot(&dir);
        assert!(off.norm() < 1e-8, "{p} is {} m off the line", off.norm());
    }
}

#[test]
fn a_planar_arm_animates_into_frames_gif_and_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let robot = robot();
    let mut req = MotionRequest::new(Motion::Forward {
        from: vec![0.0, 0.5],
        to: vec![1.5, -0.5],
    });
    req.timing.frames = Some(4);
    let mut out = OutputRequest::new(dir.path().join("out"));
    out.size = (64, 48);
    let report = animate(&robot, &req, &out, |_, _| {}).unwrap();
    assert_eq!(report.arm, "planar2");
    assert_eq!(report.samples, 4);
    let names: Vec<String> = report
        .files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "planar2_frames",
            "planar2.gif",
            "planar2.mcap",
            "planar2_joints.png"
        ]
    );
    assert_eq!(
        std::fs::read_dir(out.dir.join("planar2_frames"))
            .unwrap()
            .count(),
        4
    );
    // Only the outputs are left: no staging folder.
    assert_eq!(std::fs::read_dir(&out.dir).unwrap().count(), 4);
}
