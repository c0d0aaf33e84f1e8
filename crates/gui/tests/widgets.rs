//! The window driven through AccessKit with egui_kittest, no real window:
//! sliders and typed joints move the readouts, Solve lists every branch,
//! bad values show the command line's message, Animate and the timeline,
//! the keyboard, Export and Cancel.
#![allow(clippy::panic)] // test helpers fail loudly

use eframe::egui;
use eframe::egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use rprkin_app::{BuiltinArm, Robot};
use rprkin_gui::GuiApp;
use rprkin_gui::export::ExportEnd;
use rprkin_kin::nalgebra::Point3;
use rprkin_kin::{Arm4, Kinematics, Rpr};

/// FK agreement between the window's readouts (printed to 4 decimals) and the kinematics.
const READOUT_TOL: f64 = 5.1e-5;
/// A solution maps back onto its target.
const SOLUTION_TOL: f64 = 1e-9;

fn harness(arm: BuiltinArm) -> Harness<'static, GuiApp> {
    Harness::builder()
        .with_size([1280.0, 900.0])
        .build_eframe(move |_cc| GuiApp::new(Robot::builtin(arm)))
}

/// A label's text (AccessKit keeps it as the node's value).
fn text(n: &egui_kittest::Node<'_>) -> String {
    let a = n.accesskit_node();
    a.value().or_else(|| a.label()).unwrap_or_default()
}

/// The number after `prefix` in the one label that starts with it.
fn readout(h: &Harness<'_, GuiApp>, prefix: &str) -> f64 {
    // The label and its text run both carry the text: take the first.
    let node = h
        .get_all_by(|n| {
            n.value().is_some_and(|l| l.starts_with(prefix))
                || n.label().is_some_and(|l| l.starts_with(prefix))
        })
        .next()
        .unwrap_or_else(|| panic!("no readout {prefix:?}"));
    let label = text(&node);
    label[prefix.len()..]
        .split_whitespace()
        .next()
        .and_then(|v| v.trim_end_matches('°').parse().ok())
        .unwrap_or_else(|| panic!("no number in readout {label:?}"))
}

fn tool(h: &Harness<'_, GuiApp>) -> Point3<f64> {
    Point3::new(
        readout(h, "Px = "),
        readout(h, "Py = "),
        readout(h, "Pz = "),
    )
}

/// Replaces the text of the field labelled `label` with `text` and presses Enter.
fn type_into(h: &mut Harness<'_, GuiApp>, label: &str, text: &str) {
    let field = h.get_by_role_and_label(Role::TextInput, label);
    field.focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_role_and_label(Role::TextInput, label)
        .type_text(text);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
}

#[test]
fn typing_a_joint_moves_the_readouts() {
    let mut h = harness(BuiltinArm::Rpr);
    type_into(&mut h, "θA", "30");
    type_into(&mut h, "S_A", "1.2");
    type_into(&mut h, "θB", "-45");
    let q = [30f64.to_radians(), 1.2, (-45f64).to_radians()];
    assert_eq!(h.state().session.joints(), &q);
    let want = Rpr::default().fk(&q).expect("in limits");
    assert!(
        (tool(&h) - want).amax() < READOUT_TOL,
        "{} vs {want}",
        tool(&h)
    );
}

#[test]
fn dragging_a_slider_moves_the_readouts() {
    let mut h = harness(BuiltinArm::Arm4);
    let slider = h.get_by_role_and_label(Role::Slider, "t2");
    slider.set_value_accesskit(40.0);
    h.run_steps(2);
    let q = h.state().session.joints().to_vec();
    assert!((q[1] - 40f64.to_radians()).abs() < 1e-12, "{q:?}");
    let want = Arm4::default().fk(&q).expect("in limits");
    assert!((tool(&h) - want).amax() < READOUT_TOL);
    let phi = readout(&h, "φ = ");
    assert!((phi - (q[1] + q[2] + q[3]).to_degrees()).abs() < 0.006);
}

#[test]
fn an_out_of_limit_value_shows_the_command_lines_message() {
    let mut h = harness(BuiltinArm::Rpr);
    let before = h.state().session.joints().to_vec();
    type_into(&mut h, "θB", "400");
    let arm = Rpr::default();
    let mut q = before.clone();
    q[2] = 400f64.to_radians();
    let message = arm
        .validate(&q)
        .expect_err("out of limits")
        .in_degrees()
        .to_string();
    // What `rprkin animate --from-joints 0,0,400 …` prints after "rprkin: ".
    assert_eq!(
        message,
        "joint \"theta_b\" (index 2) = 400.000° outside [-90.000°, 90.000°]"
    );
    h.get_by_label(&message);
    assert_eq!(
        h.state().session.joints(),
        &before[..],
        "a refused value moved the arm"
    );
    type_into(&mut h, "θB", "abc");
    h.get_by_label("θB: \"abc\" is not a number");
}

#[test]
fn solve_lists_every_branch_and_each_reaches_the_target() {
    let mut h = harness(BuiltinArm::Arm4);
    h.get_by_label("Inverse").click();
    h.run_steps(2);
    let target = Point3::new(0.3, 0.05, 0.2);
    type_into(&mut h, "x (m)", "0.3");
    type_into(&mut h, "y (m)", "0.05");
    type_into(&mut h, "z (m)", "0.2");
    type_into(&mut h, "φ (°)", "-60");
    h.get_by_label("Solve").click();
    h.run_steps(2);
    let pitch = (-60f64).to_radians();
    let arm = Arm4::default();
    let expected = arm.ik_all(&target, pitch).expect("finite").len();
    assert!(expected >= 2, "the test point should have several branches");
    let rows = h
        .get_all_by(|n| n.label().is_some_and(|l| l.starts_with('#')))
        .count();
    assert_eq!(rows, expected);
    let set = h
        .state()
        .session
        .solved
        .as_ref()
        .expect("solved")
        .set
        .clone();
    assert_eq!(set.solutions.len(), expected);
    assert!(set.closed_form);
    for q in &set.solutions {
        assert!((arm.fk(q).expect("in limits") - target).norm() < SOLUTION_TOL);
        let phi = rprkin_kin::wrap_to_pi(q[1] + q[2] + q[3] - pitch);
        assert!(phi.abs() < SOLUTION_TOL, "pitch off by {phi}");
    }
    h.get_by_label_contains("nearest");
    // Clicking a row moves the arm there.
    let last = set.solutions.len();
    h.get_by_label_contains(&format!("#{last} ")).click();
    h.run_steps(2);
    assert_eq!(h.state().session.joints(), &set.solutions[last - 1][..]);
    assert!((tool(&h) - target).amax() < READOUT_TOL);
}

#[test]
fn an_unreachable_target_says_why() {
    let mut h = harness(BuiltinArm::Rpr);
    h.get_by_label("Inverse").click();
    h.run_steps(2);
    type_into(&mut h, "x (m)", "50");
    h.get_by_label("Solve").click();
    h.run_steps(2);
    let e = h.state().session.solve_error.clone().expect("an error");
    h.get_by_label(&e);
    assert!(h.state().session.solved.is_none());
}

#[test]
fn animate_then_scrub_to_the_end_reaches_the_final_point() {
    let mut h = harness(BuiltinArm::Rpr);
    h.get_by_role_and_label(Role::Button, "Animate").click();
    h.run_steps(2);
    let n = h.state().session.frame_count();
    assert_eq!(n, 60);
    h.get_by_label("Pause").click();
    h.run_steps(1);
    h.get_by_role_and_label(Role::Slider, "Frame")
        .set_value_accesskit((n - 1) as f64);
    h.run_steps(2);
    let s = &h.state().session;
    assert_eq!(s.playback.frame, n - 1);
    let last = s.plan.as_ref().expect("planned").trajectory.q[n - 1].clone();
    assert_eq!(s.joints(), &last[..]);
    let (_, pf) = rprkin_app::robot::RPR_DEMO;
    assert!((tool(&h) - Point3::from(pf)).amax() < READOUT_TOL);
    // The arrow keys step the timeline, Space plays, Home resets.
    h.key_press(egui::Key::ArrowLeft);
    h.run_steps(1);
    assert_eq!(h.state().session.playback.frame, n - 2);
    // A slow frame before the key (a loaded machine) must not carry playback
    // past the last frame on the frame that starts it.
    std::thread::sleep(std::time::Duration::from_millis(150));
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    assert!(h.state().session.playback.playing);
    assert_eq!(h.state().session.playback.frame, n - 2);
    h.key_press(egui::Key::Home);
    h.run_steps(1);
    assert_eq!(h.state().session.joints(), &Rpr::default().neutral()[..]);
}

#[test]
fn a_path_through_the_hole_is_refused_with_the_planners_message() {
    let mut h = harness(BuiltinArm::Rpr);
    h.get_by_label("Inverse").click();
    h.run_steps(2);
    // The RPR arm cannot reach its own axis closer than its offset: a
    // straight line through the axis leaves the workspace.
    let robot = Robot::builtin(BuiltinArm::Rpr);
    {
        let s = &mut h.state_mut().session;
        s.anim.start_point = ["1.5".into(), "0".into(), "1.5".into()];
        s.anim.final_point = ["-1.5".into(), "0".into(), "1.5".into()];
        s.anim.path = rprkin_app::PathKind::Cartesian;
    }
    let req = h.state().session.motion_request().expect("fields parse");
    let want = rprkin_app::plan(&robot, &req)
        .expect_err("through the hole")
        .in_degrees()
        .to_string();
    h.get_by_role_and_label(Role::Button, "Animate").click();
    h.run_steps(2);
    h.get_by_label(&want);
}

#[test]
fn export_writes_what_rprkin_animate_writes_and_cancel_writes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut h = harness(BuiltinArm::Rpr);
    let out = dir.path().join("window");
    h.state_mut().export_dir = out.display().to_string();
    h.state_mut().export_outputs.frames = false;
    h.get_by_label("Export").click_accesskit();
    let end = wait_for_export(&mut h);
    assert!(matches!(end, ExportEnd::Done(_)), "{end:?}");
    // The same request through the library, as `rprkin animate` runs it.
    let robot = Robot::builtin(BuiltinArm::Rpr);
    let req = h.state().session.motion_request().expect("fields parse");
    let mut cli = h.state().output_request();
    cli.dir = dir.path().join("cli");
    rprkin_app::animate(&robot, &req, &cli, |_, _| {}).expect("animate");
    for name in ["rpr.gif", "rpr_joints.png"] {
        let a = std::fs::read(out.join(name)).expect("window's file");
        let b = std::fs::read(cli.dir.join(name)).expect("library's file");
        assert!(a == b, "{name} differs");
    }
    assert!(out.join("rpr.mcap").is_file());

    // Cancel: a long animation stopped part-way leaves nothing behind.
    let cancelled = dir.path().join("cancelled");
    h.state_mut().export_dir = cancelled.display().to_string();
    h.state_mut().export_outputs.frames = true;
    h.state_mut().session.anim.frames = "3000".into();
    h.get_by_label("Export").click_accesskit();
    h.run_steps(2);
    assert!(
        h.state().export.is_some(),
        "not exporting: {:?}",
        h.state().export_end
    );
    h.get_by_label("Cancel").click_accesskit();
    let end = wait_for_export(&mut h);
    assert_eq!(end, ExportEnd::Cancelled);
    h.get_by_label("export cancelled: nothing was written");
    let left: Vec<_> = std::fs::read_dir(&cancelled)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(
        left.iter().all(|n| n.to_string_lossy().starts_with('.')),
        "cancelled export left {left:?}"
    );
}

fn wait_for_export(h: &mut Harness<'_, GuiApp>) -> ExportEnd {
    for _ in 0..6000 {
        h.step();
        if h.state().export.is_none()
            && let Some(end) = &h.state().export_end
        {
            return end.clone();
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    panic!("the export did not finish in two minutes");
}

#[test]
fn a_urdf_chain_solves_numerically_from_the_current_pose() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/mesh_arm/urdf/mesh_arm.urdf"
    );
    let robot = Robot::from_urdf_file(std::path::Path::new(urdf), None).expect("loads");
    let mut h = Harness::builder()
        .with_size([1280.0, 900.0])
        .build_eframe(move |_cc| GuiApp::new(robot));
    let s = &h.state().session;
    assert!(s.takes_pose);
    // Four joints cannot match a full pose: the point is the default target.
    assert!(!s.target.orientation);
    let arm = s.robot().shared_model();
    let q: Vec<f64> = arm.joints().iter().map(|j| j.limits.clamp(0.3)).collect();
    h.state_mut().session.set_joints(&q).expect("in limits");
    h.run_steps(1);
    h.get_by_label("Inverse").click();
    h.run_steps(1);
    h.get_by_label("Use current pose").click();
    h.run_steps(1);
    h.get_by_label("Reset").click();
    h.run_steps(1);
    h.get_by_label("Solve").click();
    h.run_steps(2);
    let solved = h
        .state()
        .session
        .solved
        .clone()
        .unwrap_or_else(|| panic!("not solved: {:?}", h.state().session.solve_error));
    assert!(!solved.set.closed_form);
    // The target fields hold the point to 4 decimals.
    let want = arm.fk_point_unchecked(&q);
    let got = arm.fk_point_unchecked(&solved.set.solutions[0]);
    assert!((got - want).amax() < 5.1e-5, "{got} vs {want}");
    h.get_by_label_contains("#1 ").click();
    h.run_steps(2);
    assert!((tool(&h) - want).amax() < 1e-4);
}

#[test]
fn open_urdf_loads_a_file_and_shows_a_bad_one_s_error() {
    let mut h = harness(BuiltinArm::Rpr);
    h.get_by_label("Open URDF…").click();
    h.run_steps(2);
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("bad.urdf"), "<robot name=\"r\"><link").expect("write");
    let good = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/mesh_arm/urdf/mesh_arm.urdf"
    );
    // A bad file: the load error in the dialog, the arm unchanged.
    h.state_mut()
        .open_urdf
        .as_mut()
        .expect("the dialog is open")
        .path = dir.path().join("bad.urdf").display().to_string();
    h.get_by_label("Open").click();
    h.run_steps(2);
    let e = h
        .state()
        .open_urdf
        .as_ref()
        .and_then(|d| d.error.clone())
        .expect("an error");
    assert!(e.contains("bad.urdf"), "{e}");
    h.get_by_label(&e);
    assert_eq!(h.state().session.robot().name(), "rpr");
    // Typed into the File field: the chain opens and the dialog closes.
    type_into(&mut h, "File", good);
    h.get_by_label("Open").click();
    h.run_steps(2);
    assert!(h.state().open_urdf.is_none());
    assert_eq!(h.state().session.robot().name(), "mesh_arm");
    assert_eq!(h.state().session.joints().len(), 4);
}
