//! The window rendered by egui_kittest's wgpu renderer (it prefers CPU
//! adapters: llvmpipe or lavapipe here) and compared with reference images
//! in `tests/snapshots/` (`UPDATE_SNAPSHOTS=1` rewrites them; look at them
//! before committing). The 3-D view is drawn by rprkin-render on the
//! harness's own device, so these pictures show it too.
#![allow(clippy::panic)] // test helpers fail loudly

use eframe::egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use rprkin_app::{BuiltinArm, Robot};
use rprkin_gui::GuiApp;

/// Pixels (of 921,600) allowed to differ beyond kittest's per-pixel
/// threshold: GL and Vulkan on llvmpipe differ in up to 15; a change in how
/// the view is drawn (its anti-aliased edges, a colour) moves thousands.
const MAX_FAILED_PIXELS: usize = 200;

fn snapshot(h: &mut Harness<'_, GuiApp>, name: &str) {
    h.snapshot_options(
        name,
        &SnapshotOptions::new().max_failed_pixels(MAX_FAILED_PIXELS),
    );
}

fn harness(arm: BuiltinArm) -> Harness<'static, GuiApp> {
    Harness::builder()
        .with_size([1280.0, 720.0])
        .wgpu()
        .build_eframe(move |_cc| GuiApp::new(Robot::builtin(arm)))
}

/// Pixels of the image's right-hand two thirds (the 3-D view) that are
/// strongly coloured: the arm's links and markers, not grey grid or panel.
fn coloured_view_pixels(width: u32, rgba: &[u8]) -> usize {
    let x0 = (width / 3) as usize;
    rgba.chunks_exact(4)
        .enumerate()
        .filter(|(k, p)| {
            let (hi, lo) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            k % width as usize >= x0 && hi - lo > 80
        })
        .count()
}

fn settle(h: &mut Harness<'_, GuiApp>) {
    h.run_steps(4);
    let v = &h.state().viewport;
    assert!(v.drawn > 0, "the 3-D view was not drawn: {:?}", v.error);
}

#[test]
fn rpr_window_at_home() {
    let mut h = harness(BuiltinArm::Rpr);
    settle(&mut h);
    let img = h.render().unwrap_or_else(|e| panic!("render: {e}"));
    let n = coloured_view_pixels(img.width(), img.as_raw());
    assert!(n > 2000, "the view shows no arm ({n} coloured pixels)");
    snapshot(&mut h, "rpr_window");
}

#[test]
fn arm4_window_with_its_branches_solved() {
    let mut h = harness(BuiltinArm::Arm4);
    h.get_by_label("Inverse").click();
    h.run_steps(1);
    {
        let s = &mut h.state_mut().session;
        s.target.point = ["0.3".into(), "0.05".into(), "0.2".into()];
        s.target.pitch = "-60".into();
    }
    h.get_by_role_and_label(Role::Button, "Solve").click();
    settle(&mut h);
    assert_eq!(
        h.state()
            .session
            .solved
            .as_ref()
            .map(|s| s.set.solutions.len()),
        Some(2)
    );
    snapshot(&mut h, "arm4_solved");
}

#[test]
fn rpr_window_mid_animation() {
    let mut h = harness(BuiltinArm::Rpr);
    h.get_by_role_and_label(Role::Button, "Animate").click();
    h.run_steps(1);
    h.state_mut().session.seek(30);
    settle(&mut h);
    snapshot(&mut h, "rpr_animation");
}
