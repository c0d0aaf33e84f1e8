//! Open URDF: a small file browser drawn with egui (folders and `.urdf`
//! files), a path field, the tip link, and the load error beside them.

use std::path::{Path, PathBuf};

use eframe::egui;
use rprkin_app::Robot;

/// The Open URDF window's state.
#[derive(Debug, Clone)]
pub struct OpenUrdf {
    /// The folder listed.
    pub dir: PathBuf,
    /// The file to open, as typed or picked.
    pub path: String,
    /// The tip link (empty: the only leaf link).
    pub tip: String,
    /// Why the last Open failed.
    pub error: Option<String>,
    entries: Vec<(String, bool)>,
}

/// Most entries listed in one folder.
const MAX_ENTRIES: usize = 500;

impl OpenUrdf {
    /// The dialog on `dir`.
    pub fn new(dir: PathBuf) -> Self {
        let mut d = OpenUrdf {
            dir,
            path: String::new(),
            tip: String::new(),
            error: None,
            entries: Vec::new(),
        };
        d.list();
        d
    }

    /// Reads the folder: sub-folders first, then `.urdf` files, by name.
    fn list(&mut self) {
        self.entries.clear();
        match std::fs::read_dir(&self.dir) {
            Ok(rd) => {
                for e in rd.flatten().take(10 * MAX_ENTRIES) {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let is_dir = e.path().is_dir();
                    let urdf = Path::new(&name)
                        .extension()
                        .is_some_and(|x| x.eq_ignore_ascii_case("urdf"));
                    if (is_dir && !name.starts_with('.')) || urdf {
                        self.entries.push((name, is_dir));
                    }
                }
                self.entries
                    .sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
                self.entries.truncate(MAX_ENTRIES);
            }
            Err(e) => self.error = Some(format!("cannot list {}: {e}", self.dir.display())),
        }
    }

    fn enter(&mut self, dir: PathBuf) {
        self.dir = dir;
        self.error = None;
        self.list();
    }

    /// Loads the chosen file with the extra packages.
    ///
    /// # Errors
    /// The load error (file, line, what is wrong; or the leaf links when the tip is unknown).
    pub fn load(&self, packages: &[(String, PathBuf)]) -> Result<Robot, String> {
        if self.path.trim().is_empty() {
            return Err("choose a .urdf file".into());
        }
        let path = PathBuf::from(self.path.trim());
        let path = if path.is_relative() {
            self.dir.join(path)
        } else {
            path
        };
        let tip = Some(self.tip.trim()).filter(|t| !t.is_empty());
        Robot::from_urdf_file(&path, tip)
            .map(|r| r.with_packages(packages))
            .map_err(|e| e.to_string())
    }

    /// Draws the dialog; returns the robot once one was opened, and whether
    /// the dialog is still open.
    pub fn show(
        &mut self,
        ctx: &egui::Context,
        packages: &[(String, PathBuf)],
    ) -> (Option<Robot>, bool) {
        let mut open = true;
        let mut loaded = None;
        let mut go = None;
        egui::Window::new("Open URDF")
            .open(&mut open)
            .default_width(460.0)
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Up").clicked()
                        && let Some(parent) = self.dir.parent()
                    {
                        go = Some(parent.to_path_buf());
                    }
                    ui.label(self.dir.display().to_string());
                });
                egui::ScrollArea::vertical()
                    .max_height(260.0)
                    .show(ui, |ui| {
                        for (name, is_dir) in &self.entries {
                            let text = if *is_dir {
                                format!("{name}/")
                            } else {
                                name.clone()
                            };
                            let picked = !*is_dir && self.path == *name;
                            if ui.selectable_label(picked, text).clicked() {
                                if *is_dir {
                                    go = Some(self.dir.join(name));
                                } else {
                                    self.path = name.clone();
                                }
                            }
                        }
                    });
                ui.horizontal(|ui| {
                    let l = ui.label("File");
                    ui.text_edit_singleline(&mut self.path).labelled_by(l.id);
                });
                ui.horizontal(|ui| {
                    let l = ui.label("Tip link");
                    ui.add(
                        egui::TextEdit::singleline(&mut self.tip).hint_text("the only leaf link"),
                    )
                    .labelled_by(l.id);
                });
                if ui.button("Open").clicked() {
                    match self.load(packages) {
                        Ok(r) => loaded = Some(r),
                        Err(e) => self.error = Some(e),
                    }
                }
                if let Some(e) = &self.error {
                    ui.colored_label(egui::Color32::from_rgb(180, 30, 30), e);
                }
            });
        if let Some(dir) = go {
            self.enter(dir);
        }
        let still_open = open && loaded.is_none();
        (loaded, still_open)
    }
}
