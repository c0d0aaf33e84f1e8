//! The window: a top bar (arm, mode, Reset, view presets), the controls on
//! the left (joints, readouts, inverse mode, animation), the timeline and
//! export at the bottom, the 3-D view in the middle.

use std::path::PathBuf;
use std::time::Instant;

use eframe::egui;
use rprkin_app::scene::ViewAngles;
use rprkin_app::{BuiltinArm, OutputRequest, Outputs, PathKind, Robot};
use rprkin_kin::{IkTarget, Kinematics, ProfileKind};

use crate::bench::{Bench, Outcome, Screenshot};
use crate::dialog::OpenUrdf;
use crate::export::{Export, ExportEnd};
use crate::session::{Mode, SPEEDS, Session};
use crate::viewport::Viewport;

const ERROR: egui::Color32 = egui::Color32::from_rgb(180, 30, 30);

/// Longest wall-clock step playback takes in one frame, seconds (a stalled
/// frame does not jump the animation).
const MAX_STEP: f64 = 0.1;

/// The application: the session, the view, and the export and dialog state.
pub struct GuiApp {
    /// What is shown and edited.
    pub session: Session,
    /// The 3-D view.
    pub viewport: Viewport,
    /// The export folder, as typed.
    pub export_dir: String,
    /// Which files an export writes.
    pub export_outputs: Outputs,
    /// The running export.
    pub export: Option<Export>,
    /// How the last export ended.
    pub export_end: Option<ExportEnd>,
    /// The Open URDF window, while open.
    pub open_urdf: Option<OpenUrdf>,
    packages: Vec<(String, PathBuf)>,
    last_frame: Option<Instant>,
    screenshot: Option<Screenshot>,
    bench: Option<Bench>,
}

impl GuiApp {
    /// The window on `robot`.
    pub fn new(robot: Robot) -> Self {
        GuiApp {
            session: Session::new(robot),
            viewport: Viewport::default(),
            export_dir: "out".into(),
            export_outputs: Outputs {
                frames: true,
                gif: true,
                mcap: true,
                plot: true,
                video: None,
            },
            export: None,
            export_end: None,
            open_urdf: None,
            packages: Vec::new(),
            last_frame: None,
            screenshot: None,
            bench: None,
        }
    }

    /// Packages (`NAME=DIR`) to find meshes of URDFs opened later.
    pub fn with_packages(mut self, packages: Vec<(String, PathBuf)>) -> Self {
        self.packages = packages;
        self
    }

    /// Saves a screenshot once the arm is drawn, then closes.
    pub fn with_screenshot(mut self, path: PathBuf, outcome: Outcome) -> Self {
        self.screenshot = Some(Screenshot::new(path, outcome));
        self
    }

    /// Runs the benchmark, then closes.
    pub fn with_bench(mut self, seconds: f64, outcome: Outcome) -> Self {
        self.bench = Some(Bench::new(seconds, outcome));
        self
    }

    /// Opens another arm: a new session, the view framed again.
    pub fn open(&mut self, robot: Robot) {
        self.session = Session::new(robot);
        self.viewport.fit();
        self.export_end = None;
    }

    /// The export request for the current animation: the same files
    /// `rprkin animate` writes for it, at the command line's default size.
    pub fn output_request(&self) -> OutputRequest {
        let mut out = OutputRequest::new(self.export_dir.trim());
        out.outputs = self.export_outputs;
        // From where the view looks now (a preset, or wherever it was orbited to).
        out.angles = self
            .viewport
            .orbit
            .map_or(self.viewport.angles, |o| ViewAngles {
                azimuth: o.azimuth,
                elevation: o.elevation,
            });
        out.decorations = self.session.decorations;
        out
    }

    /// Starts exporting the typed animation (`wake` is called on progress).
    pub fn start_export(&mut self, wake: impl Fn() + Send + 'static) {
        if self.export.is_some() {
            return;
        }
        match self.session.motion_request() {
            Ok(req) => {
                self.export_end = None;
                self.export = Some(Export::start(
                    self.session.robot().clone(),
                    req,
                    self.output_request(),
                    wake,
                ));
            }
            Err(e) => self.export_end = Some(ExportEnd::Failed(e)),
        }
    }

    /// Space plays or pauses, Home resets, ← → step the timeline (while no text field has the keyboard).
    fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, home, left, right) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::Home),
                i.key_pressed(egui::Key::ArrowLeft),
                i.key_pressed(egui::Key::ArrowRight),
            )
        });
        let s = &mut self.session;
        if space {
            s.toggle_play();
        }
        if home {
            s.reset();
        }
        if left {
            s.seek(s.playback.frame.saturating_sub(1));
        }
        if right {
            s.seek(s.playback.frame + 1);
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let name = self.session.robot().name().to_owned();
            let mut pick = None;
            egui::ComboBox::from_label("Arm")
                .selected_text(name)
                .show_ui(ui, |ui| {
                    if ui.selectable_label(false, "RPR").clicked() {
                        pick = Some(BuiltinArm::Rpr);
                    }
                    if ui.selectable_label(false, "four-joint").clicked() {
                        pick = Some(BuiltinArm::Arm4);
                    }
                });
            if let Some(kind) = pick {
                self.open(Robot::builtin(kind));
            }
            if ui.button("Open URDF…").clicked() {
                let dir = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
                self.open_urdf = Some(OpenUrdf::new(dir));
            }
            ui.separator();
            let s = &mut self.session;
            ui.selectable_value(&mut s.mode, Mode::Forward, "Forward");
            ui.selectable_value(&mut s.mode, Mode::Inverse, "Inverse");
            ui.separator();
            if ui
                .button("Reset")
                .on_hover_text("home pose (Home)")
                .clicked()
            {
                s.reset();
            }
            ui.separator();
            for (name, angles) in [
                ("Iso", ViewAngles::ISO),
                ("Front", ViewAngles::FRONT),
                ("Side", ViewAngles::SIDE),
                ("Top", ViewAngles::TOP),
            ] {
                if ui.button(name).clicked() {
                    self.viewport.look(angles);
                }
            }
            if ui.button("Fit").clicked() {
                self.viewport.fit();
            }
        });
    }

    fn joints(&mut self, ui: &mut egui::Ui) {
        ui.heading("Joints");
        let s = &mut self.session;
        let joints = s.robot().model().joints().to_vec();
        egui::Grid::new("joints").num_columns(4).show(ui, |ui| {
            for (i, j) in joints.iter().enumerate() {
                let unit = j.display_unit();
                let (lo, hi) = j.sampling_range();
                let mut v = unit.from_si(s.joints()[i]);
                let name = j.display_name().to_owned();
                let l = ui.label(&name);
                let slider = egui::Slider::new(&mut v, unit.from_si(lo)..=unit.from_si(hi))
                    .show_value(false);
                if ui.add(slider).labelled_by(l.id).changed() {
                    let _ = s.set_joint(i, unit.to_si(v));
                }
                let field = ui
                    .add(
                        egui::TextEdit::singleline(&mut s.fields[i])
                            .desired_width(70.0)
                            .id_salt(("joint field", i)),
                    )
                    .accessible_name(&name);
                let field = field.on_hover_text(format!("{name} value ({})", unit.suffix().trim()));
                if field.lost_focus() {
                    let _ = s.apply_field(i);
                }
                ui.label(unit.suffix().trim());
                ui.end_row();
                if let Some(e) = &s.field_errors[i] {
                    ui.label("");
                    ui.colored_label(ERROR, e);
                    ui.end_row();
                }
            }
        });
    }

    fn readouts(&mut self, ui: &mut egui::Ui) {
        ui.heading("Tool");
        let r = self.session.readouts();
        egui::Grid::new("readouts").num_columns(2).show(ui, |ui| {
            for (name, value) in [("Px", r.point.x), ("Py", r.point.y), ("Pz", r.point.z)] {
                ui.label(format!("{name} = {} m", fixed(value, 4)));
                ui.end_row();
            }
            let (roll, pitch, yaw) = r.rpy;
            for (name, value) in [("roll", roll), ("pitch", pitch), ("yaw", yaw)] {
                ui.label(format!("{name} = {}°", fixed(value.to_degrees(), 2)));
                ui.end_row();
            }
            if let Some(phi) = r.tool_pitch {
                ui.label(format!("φ = {}°", fixed(phi.to_degrees(), 2)));
                ui.end_row();
            }
        });
        if ui.button("Copy").on_hover_text(r.text()).clicked() {
            ui.ctx().copy_text(r.text());
        }
    }

    fn inverse(&mut self, ui: &mut egui::Ui) {
        ui.heading("Target");
        let s = &mut self.session;
        let robot = s.robot().clone();
        let arm = robot.model();
        let pitch = arm.has_tool_pitch();
        let chain = s.takes_pose;
        ui.horizontal(|ui| {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                let l = ui.label(format!("{axis} (m)"));
                ui.add(
                    egui::TextEdit::singleline(&mut s.target.point[k])
                        .desired_width(56.0)
                        .id_salt(("target", k)),
                )
                .labelled_by(l.id);
            }
        });
        if pitch {
            ui.horizontal(|ui| {
                let l = ui.label("φ (°)");
                ui.add(egui::TextEdit::singleline(&mut s.target.pitch).desired_width(56.0))
                    .labelled_by(l.id);
            });
        }
        if chain {
            ui.checkbox(
                &mut s.target.orientation,
                "Orientation (roll, pitch, yaw °)",
            );
            if s.target.orientation {
                ui.horizontal(|ui| {
                    for (k, name) in ["roll", "pitch", "yaw"].iter().enumerate() {
                        let l = ui.label(*name);
                        ui.add(
                            egui::TextEdit::singleline(&mut s.target.rpy[k])
                                .desired_width(50.0)
                                .id_salt(("rpy", k)),
                        )
                        .labelled_by(l.id);
                    }
                });
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Solve").clicked() {
                s.solve();
            }
            if ui.button("Use current pose").clicked() {
                s.target_from_current();
            }
        });
        if let Some(e) = &s.solve_error {
            ui.colored_label(ERROR, e);
        }
        let Some(solved) = &s.solved else {
            return;
        };
        let set = &solved.set;
        let kind = if set.closed_form {
            format!("{} closed-form solutions", set.solutions.len())
        } else {
            "numeric solution (from the current pose)".to_owned()
        };
        ui.label(kind);
        let mut pick = None;
        for (k, q) in set.solutions.iter().enumerate() {
            let miss = residual(arm, &solved.target, q);
            let mut text = format!("#{} {}  (miss {miss:.1e} m)", k + 1, s.describe(q));
            if k == set.nearest {
                text.push_str("  nearest");
            }
            let label = if k == set.nearest {
                egui::RichText::new(text).strong()
            } else {
                egui::RichText::new(text)
            };
            if ui
                .selectable_label(k == set.nearest, label)
                .on_hover_text("move there")
                .clicked()
            {
                pick = Some(k);
            }
        }
        if let Some(j) = set.free_joint {
            ui.label(format!(
                "{} is free: the target does not set it",
                arm.joints()[j].display_name()
            ));
        }
        if let Some(k) = pick {
            let _ = s.pick_solution(k);
        }
    }

    fn animation(&mut self, ui: &mut egui::Ui) {
        ui.heading("Animate");
        let s = &mut self.session;
        let arm = s.robot().model();
        let joints = arm.joints().to_vec();
        let pitch = arm.has_tool_pitch();
        match s.mode {
            Mode::Forward => {
                egui::Grid::new("anim joints")
                    .num_columns(3)
                    .show(ui, |ui| {
                        ui.label("");
                        ui.label("start");
                        ui.label("final");
                        ui.end_row();
                        for (i, j) in joints.iter().enumerate() {
                            ui.label(format!(
                                "{} ({})",
                                j.display_name(),
                                j.display_unit().suffix().trim()
                            ));
                            for (which, fields) in [
                                ("start", &mut s.anim.start_joints),
                                ("final", &mut s.anim.final_joints),
                            ] {
                                ui.add(
                                    egui::TextEdit::singleline(&mut fields[i])
                                        .desired_width(64.0)
                                        .id_salt((which, i)),
                                )
                                .accessible_name(format!("{which} {}", j.display_name()));
                            }
                            ui.end_row();
                        }
                    });
            }
            Mode::Inverse => {
                egui::Grid::new("anim points")
                    .num_columns(4)
                    .show(ui, |ui| {
                        for (which, fields) in [
                            ("Ps", &mut s.anim.start_point),
                            ("Pf", &mut s.anim.final_point),
                        ] {
                            ui.label(format!("{which} (m)"));
                            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                                ui.add(
                                    egui::TextEdit::singleline(&mut fields[k])
                                        .desired_width(56.0)
                                        .id_salt((which, k)),
                                )
                                .accessible_name(format!("{which} {axis}"));
                            }
                            ui.end_row();
                        }
                        if pitch {
                            ui.label("φ start, final (°)");
                            for k in 0..2 {
                                ui.add(
                                    egui::TextEdit::singleline(&mut s.anim.pitch[k])
                                        .desired_width(56.0)
                                        .id_salt(("pitch", k)),
                                )
                                .accessible_name(["start φ", "final φ"][k]);
                            }
                            ui.end_row();
                        }
                    });
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Start = current").clicked() {
                s.animation_end_from_current(false);
            }
            if ui.button("Final = current").clicked() {
                s.animation_end_from_current(true);
            }
        });
        egui::Grid::new("anim timing")
            .num_columns(2)
            .show(ui, |ui| {
                let l = ui.label("Path");
                egui::ComboBox::from_id_salt("path")
                    .selected_text(s.anim.path.name())
                    .show_ui(ui, |ui| {
                        for p in [PathKind::Joint, PathKind::Cartesian] {
                            ui.selectable_value(&mut s.anim.path, p, p.name());
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui.label("Profile");
                egui::ComboBox::from_id_salt("profile")
                    .selected_text(s.anim.profile.to_string())
                    .show_ui(ui, |ui| {
                        for p in [
                            ProfileKind::Linear,
                            ProfileKind::Cubic,
                            ProfileKind::Quintic,
                            ProfileKind::Trapezoidal,
                        ] {
                            ui.selectable_value(&mut s.anim.profile, p, p.to_string());
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.end_row();
                if s.anim.profile == ProfileKind::Trapezoidal {
                    let l = ui.label("Max velocity");
                    ui.text_edit_singleline(&mut s.anim.max_velocity)
                        .labelled_by(l.id)
                        .on_hover_text("per joint, °/s or m/s, comma-separated");
                    ui.end_row();
                    let l = ui.label("Max acceleration");
                    ui.text_edit_singleline(&mut s.anim.max_acceleration)
                        .labelled_by(l.id)
                        .on_hover_text("per joint, °/s² or m/s², comma-separated");
                    ui.end_row();
                }
                for (name, field, hint) in [
                    ("Frames", &mut s.anim.frames, "60"),
                    ("Duration (s)", &mut s.anim.duration, "from the frames"),
                    ("fps", &mut s.anim.fps, "30"),
                ] {
                    let l = ui.label(name);
                    ui.add(
                        egui::TextEdit::singleline(field)
                            .hint_text(hint)
                            .desired_width(80.0),
                    )
                    .labelled_by(l.id);
                    ui.end_row();
                }
            });
        ui.horizontal(|ui| {
            ui.checkbox(&mut s.decorations.path, "Tool path");
            ui.checkbox(&mut s.decorations.markers, "Markers");
            ui.checkbox(&mut s.decorations.triads, "Frames");
        });
        if ui.button("Animate").clicked() {
            s.animate();
        }
        if let Some(e) = &s.anim_error {
            ui.colored_label(ERROR, e);
        }
    }

    fn timeline(&mut self, ui: &mut egui::Ui) {
        let s = &mut self.session;
        let n = s.frame_count();
        ui.horizontal(|ui| {
            ui.add_enabled_ui(n > 0, |ui| {
                let label = if s.playback.playing { "Pause" } else { "Play" };
                if ui.button(label).on_hover_text("Space").clicked() {
                    s.toggle_play();
                }
                let mut k = s.playback.frame;
                let last = n.saturating_sub(1);
                let l = ui.label("Frame");
                if ui
                    .add(egui::Slider::new(&mut k, 0..=last).integer())
                    .labelled_by(l.id)
                    .changed()
                {
                    s.seek(k);
                }
                let duration = s.plan.as_ref().map_or(0.0, |p| p.duration());
                ui.label(format!("t = {:.2} / {duration:.2} s", s.playback.clock));
                ui.checkbox(&mut s.playback.looping, "Loop");
                egui::ComboBox::from_label("Speed")
                    .selected_text(format!("{}×", s.playback.speed))
                    .show_ui(ui, |ui| {
                        for v in SPEEDS {
                            ui.selectable_value(&mut s.playback.speed, v, format!("{v}×"));
                        }
                    });
            });
        });
        ui.horizontal(|ui| {
            let l = ui.label("Export to");
            ui.add(egui::TextEdit::singleline(&mut self.export_dir).desired_width(160.0))
                .labelled_by(l.id);
            let o = &mut self.export_outputs;
            ui.checkbox(&mut o.frames, "frames");
            ui.checkbox(&mut o.gif, "GIF");
            ui.checkbox(&mut o.mcap, "MCAP");
            ui.checkbox(&mut o.plot, "plot");
            let l = ui.label("video");
            egui::ComboBox::from_id_salt("video")
                .selected_text(o.video.map_or("none", |v| v.name()))
                .width(64.0)
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut o.video, None, "none");
                    for v in rprkin_app::VideoFormat::ALL {
                        ui.selectable_value(&mut o.video, Some(v), v.name());
                    }
                })
                .response
                .labelled_by(l.id);
            match &self.export {
                Some(job) => {
                    let (done, total) = job.progress();
                    let f = if total > 0 {
                        done as f32 / total as f32
                    } else {
                        0.0
                    };
                    ui.add(
                        egui::ProgressBar::new(f)
                            .desired_width(160.0)
                            .text(format!("{done}/{total} frames")),
                    );
                    if ui
                        .add_enabled(!job.cancelling(), egui::Button::new("Cancel"))
                        .clicked()
                    {
                        job.cancel();
                    }
                }
                None => {
                    if ui.button("Export").clicked() {
                        let ctx = ui.ctx().clone();
                        self.start_export(move || ctx.request_repaint());
                    }
                }
            }
        });
        match &self.export_end {
            Some(ExportEnd::Done(m)) => {
                ui.label(m);
            }
            Some(ExportEnd::Cancelled) => {
                ui.label("export cancelled: nothing was written");
            }
            Some(ExportEnd::Failed(e)) => {
                ui.colored_label(ERROR, format!("export failed: {e}"));
            }
            None => {}
        }
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        self.joints(ui);
        ui.separator();
        self.readouts(ui);
        ui.separator();
        if self.session.mode == Mode::Inverse {
            self.inverse(ui);
            ui.separator();
        }
        self.animation(ui);
        let warnings = &self.session.robot().visuals().warnings;
        if !warnings.is_empty() {
            ui.separator();
            ui.collapsing(format!("{} warnings", warnings.len()), |ui| {
                for w in warnings {
                    ui.label(w);
                }
            });
        }
    }
}

/// `v` with `digits` decimals, never "-0.00".
fn fixed(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

/// How far the solution's tool point is from the target's, metres.
fn residual(arm: &(impl Kinematics + ?Sized), target: &IkTarget, q: &[f64]) -> f64 {
    let p = arm.fk_point_unchecked(q);
    let t = match target {
        IkTarget::Position(p) | IkTarget::PositionPitch { position: p, .. } => *p,
        IkTarget::Pose(pose) => pose.translation.vector.into(),
    };
    (p - t).norm()
}

impl eframe::App for GuiApp {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // Light, like the 3-D view; set here so every integration (kittest
        // too) draws the window as it is.
        if ctx.theme() != egui::Theme::Light {
            ctx.set_theme(egui::Theme::Light);
        }
        let now = Instant::now();
        let dt = self
            .last_frame
            .map_or(0.0, |t| (now - t).as_secs_f64().min(MAX_STEP));
        self.last_frame = Some(now);
        if let Some(b) = &mut self.bench
            && b.frame(&ctx, &mut self.session, &self.viewport)
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        let was_playing = self.session.playback.playing;
        self.keyboard(&ctx);
        // The time before Play was pressed is not playback time: playing
        // started by this frame's key starts from the frame it was pressed
        // on, however long the frame before took.
        self.session.advance(if was_playing { dt } else { 0.0 });
        if self.session.playback.playing {
            ctx.request_repaint();
        }
        if let Some(job) = &mut self.export {
            match job.poll() {
                Some(end) => {
                    self.export_end = Some(end);
                    self.export = None;
                }
                None => ctx.request_repaint_after(std::time::Duration::from_millis(100)),
            }
        }
        // The panels paint no fill of their own: the window is cleared to the
        // panel colour (clear_color), which is free, where a fill is a whole
        // layer of pixels for a CPU adapter to blend.
        let bare = egui::Frame::NONE.inner_margin(egui::Margin::same(6));
        egui::Panel::top("bar")
            .frame(bare)
            .show(ui, |ui| self.top_bar(ui));
        egui::Panel::bottom("timeline")
            .frame(bare)
            .show(ui, |ui| self.timeline(ui));
        egui::Panel::left("controls")
            .frame(bare)
            .default_size(380.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let view = self.session.robot().view();
            let scene = self.session.scene(&view);
            self.viewport
                .show(ui, frame.wgpu_render_state(), scene, &view);
        });
        if let Some(d) = &mut self.open_urdf {
            let (robot, still_open) = d.show(&ctx, &self.packages);
            if !still_open {
                self.open_urdf = None;
            }
            if let Some(r) = robot {
                self.open(r);
            }
        }
        if let Some(shot) = &mut self.screenshot
            && shot.step(&ctx, &self.viewport)
        {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}
