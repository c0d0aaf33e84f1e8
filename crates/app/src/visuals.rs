//! What a robot looks like, ready to draw and record: its URDF visuals with
//! mesh files found (`package://`, `file://`, paths) and loaded, colours chosen.
//!
//! Meshes are read with the `mesh-loader` crate (STL binary and ASCII,
//! COLLADA `.dae`, OBJ). A mesh that cannot be found or read is a warning
//! naming the link and the URI, and that link is drawn as a bar instead;
//! nothing here aborts a run.
//!
//! ## Where `package://NAME/rest` is looked for, in order
//! 1. the explicit packages given ([`PackagePaths::with_package`]; the CLI's
//!    `--package-path NAME=DIR`, Python's `package_paths={"NAME": DIR}`): `DIR/rest`;
//! 2. each folder of `ROS_PACKAGE_PATH` (`:`-separated): `FOLDER/NAME/rest`,
//!    and `FOLDER/rest` when the folder itself is named NAME;
//! 3. each prefix of `AMENT_PREFIX_PATH`: `PREFIX/share/NAME/rest`;
//! 4. the folders above the URDF file: the first one named NAME, `…/NAME/rest`,
//!    and any folder above that holds a folder `NAME`: `…/NAME/rest`.
//!
//! `file:///abs/path` is that path; a plain relative path is taken relative to
//! the URDF file's folder.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rprkin_kin::nalgebra::Isometry3;
use rprkin_kin::{Kinematics, PALETTE, Shape};
use rprkin_render::{Rgba, TriMesh};

/// Largest mesh file read, bytes (256 MiB).
pub const MAX_MESH_BYTES: u64 = 256 << 20;

/// Most triangles one mesh file may have (beyond that the link is drawn as a bar).
pub const MAX_MESH_TRIANGLES: usize = 4_000_000;

/// Where `package://` URIs are looked for (see the module docs for the order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PackagePaths {
    explicit: Vec<(String, PathBuf)>,
    ros_package_path: Vec<PathBuf>,
    ament_prefix_path: Vec<PathBuf>,
    urdf_dir: Option<PathBuf>,
}

impl PackagePaths {
    /// The search path from the environment (`ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH`).
    pub fn from_env() -> Self {
        let split = |var: &str| {
            std::env::var_os(var)
                .map(|v| {
                    std::env::split_paths(&v)
                        .filter(|p| !p.as_os_str().is_empty())
                        .collect()
                })
                .unwrap_or_default()
        };
        PackagePaths {
            explicit: Vec::new(),
            ros_package_path: split("ROS_PACKAGE_PATH"),
            ament_prefix_path: split("AMENT_PREFIX_PATH"),
            urdf_dir: None,
        }
    }

    /// The same search path with package `name` at `dir` (searched first, in the order given).
    pub fn with_package(mut self, name: impl Into<String>, dir: impl Into<PathBuf>) -> Self {
        self.explicit.push((name.into(), dir.into()));
        self
    }

    /// The same search path, with the folders above `urdf_file` searched last
    /// and relative mesh paths taken from its folder.
    pub fn with_urdf_file(mut self, urdf_file: &Path) -> Self {
        self.urdf_dir = urdf_file
            .canonicalize()
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf));
        self
    }

    /// Parses `NAME=DIR` (the CLI's `--package-path`).
    ///
    /// # Errors
    /// A message when there is no `=` or the name is empty.
    pub fn parse_spec(spec: &str) -> Result<(String, PathBuf), String> {
        match spec.split_once('=') {
            Some((name, dir)) if !name.is_empty() && !dir.is_empty() => {
                Ok((name.to_owned(), PathBuf::from(dir)))
            }
            _ => Err(format!(
                "\"{spec}\" is not NAME=DIR (a ROS package name and its folder)"
            )),
        }
    }

    /// The file a mesh URI names, or why none was found (listing where it looked).
    ///
    /// ```
    /// use rprkin_app::visuals::PackagePaths;
    /// let dir = std::env::temp_dir();
    /// let paths = PackagePaths::default().with_package("my_robot", &dir);
    /// std::fs::write(dir.join("rprkin-doc-mesh.stl"), b"solid x\nendsolid x\n").unwrap();
    /// let found = paths.resolve("package://my_robot/rprkin-doc-mesh.stl").unwrap();
    /// assert_eq!(found, dir.join("rprkin-doc-mesh.stl"));
    /// assert!(paths.resolve("package://other/m.stl").is_err());
    /// ```
    ///
    /// # Errors
    /// A message naming the URI and the places searched.
    pub fn resolve(&self, uri: &str) -> Result<PathBuf, String> {
        if let Some(path) = uri.strip_prefix("file://") {
            let p = PathBuf::from(path);
            return if p.is_file() {
                Ok(p)
            } else {
                Err(format!("no file {}", p.display()))
            };
        }
        let Some(rest) = uri.strip_prefix("package://") else {
            if uri.contains("://") {
                return Err("only package:// and file:// URIs and paths are read".into());
            }
            let p = PathBuf::from(uri);
            let p = match (&self.urdf_dir, p.is_relative()) {
                (Some(dir), true) => dir.join(p),
                _ => p,
            };
            return if p.is_file() {
                Ok(p)
            } else {
                Err(format!("no file {}", p.display()))
            };
        };
        let (name, rel) = rest.split_once('/').unwrap_or((rest, ""));
        if name.is_empty() || rel.is_empty() || rel.split('/').any(|c| c == "..") {
            return Err("a package URI is package://NAME/PATH (no ..)".into());
        }
        let mut tried = Vec::new();
        let mut candidates: Vec<PathBuf> = Vec::new();
        candidates.extend(
            self.explicit
                .iter()
                .filter(|(n, _)| n == name)
                .map(|(_, d)| d.join(rel)),
        );
        for d in &self.ros_package_path {
            candidates.push(d.join(name).join(rel));
            if d.file_name().is_some_and(|f| f == name) {
                candidates.push(d.join(rel));
            }
        }
        for d in &self.ament_prefix_path {
            candidates.push(d.join("share").join(name).join(rel));
        }
        if let Some(dir) = &self.urdf_dir {
            for up in dir.ancestors() {
                if up.file_name().is_some_and(|f| f == name) {
                    candidates.push(up.join(rel));
                }
                candidates.push(up.join(name).join(rel));
            }
        }
        for c in candidates {
            if c.is_file() {
                return Ok(c);
            }
            tried.push(c);
        }
        let shown: Vec<String> = tried
            .iter()
            .take(4)
            .map(|p| p.display().to_string())
            .collect();
        Err(format!(
            "package \"{name}\" not found (give it with --package-path {name}=DIR or package_paths={{\"{name}\": DIR}}; looked in {}{})",
            if shown.is_empty() {
                "no folder: no package path, ROS_PACKAGE_PATH or AMENT_PREFIX_PATH is set".into()
            } else {
                shown.join(", ")
            },
            if tried.len() > 4 {
                format!(" and {} more", tried.len() - 4)
            } else {
                String::new()
            }
        ))
    }
}

/// One mesh of a mesh file (a COLLADA or OBJ file may hold several, each with
/// its own material): triangles for the renderer, and the indexed vertices
/// for recordings, in the file's frame and units (unscaled).
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The triangles as the renderer draws them (with the file's colour, if any).
    pub mesh: Arc<TriMesh>,
    /// The mesh's vertices.
    pub vertices: Arc<Vec<[f32; 3]>>,
    /// Its triangles, as indices into `vertices`.
    pub faces: Arc<Vec<[u32; 3]>>,
    /// The file it came from.
    pub path: Arc<PathBuf>,
}

/// The shape of a [`Part`].
#[derive(Debug, Clone)]
pub enum PartShape {
    /// A box, full edge lengths in metres.
    Box([f64; 3]),
    /// A cylinder about z, radius and length in metres.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Length, metres.
        length: f64,
    },
    /// A sphere, radius in metres.
    Sphere(f64),
    /// One mesh of a loaded mesh file, with the URDF scale.
    Mesh {
        /// The mesh.
        mesh: LoadedMesh,
        /// Scale along x, y, z.
        scale: [f64; 3],
    },
}

/// One drawable visual of a link.
#[derive(Debug, Clone)]
pub struct Part {
    /// Index of the link (in [`Kinematics::link_names`]).
    pub link: usize,
    /// Pose of the shape's frame in the link frame.
    pub origin: Isometry3<f64>,
    /// What it is.
    pub shape: PartShape,
    /// sRGB colour: the URDF material's, else the mesh file's, else the link palette's.
    pub rgba: Rgba,
}

/// A robot's drawable visuals and what could not be drawn.
#[derive(Debug, Clone, Default)]
pub struct Visuals {
    /// The visuals that can be drawn.
    pub parts: Vec<Part>,
    /// One sentence per visual left out (the link, the URI, why), plus the
    /// model's own load warnings.
    pub warnings: Vec<String>,
}

impl Visuals {
    /// Whether link `i` has at least one part.
    pub fn link_has_parts(&self, i: usize) -> bool {
        self.parts.iter().any(|p| p.link == i)
    }
}

fn palette(link: usize) -> Rgba {
    PALETTE[link % PALETTE.len()].map(|c| c as f32)
}

/// Reads one mesh file into its meshes (one per material), never panicking.
///
/// # Errors
/// A message for an unreadable, too large, malformed or empty file.
pub fn load_mesh(path: &Path) -> Result<Vec<LoadedMesh>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err("not a regular file".into());
    }
    if meta.len() > MAX_MESH_BYTES {
        return Err(format!(
            "{} bytes, more than the {MAX_MESH_BYTES} a mesh may have",
            meta.len()
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    // mesh-loader is third-party code on untrusted input: a panic is a message too.
    let parsed =
        std::panic::catch_unwind(|| mesh_loader::Loader::default().load_from_slice(&bytes, path))
            .map_err(|_| "the mesh reader failed on this file".to_owned())?
            .map_err(|e| format!("cannot parse: {e}"))?;
    let triangles: usize = parsed.meshes.iter().map(|m| m.faces.len()).sum();
    if triangles == 0 {
        return Err("the file has no triangles".into());
    }
    if triangles > MAX_MESH_TRIANGLES {
        return Err(format!(
            "{triangles} triangles, more than the {MAX_MESH_TRIANGLES} drawn"
        ));
    }
    let source = Arc::new(path.to_path_buf());
    let mut out = Vec::new();
    for (k, m) in parsed.meshes.into_iter().enumerate() {
        if m.faces.is_empty() {
            continue;
        }
        let color = parsed
            .materials
            .get(k)
            .and_then(|mat| mat.color.diffuse)
            .filter(|c| c.iter().all(|v| (0.0..=1.0).contains(v)));
        let normals = (m.normals.len() == m.vertices.len()).then_some(m.normals.as_slice());
        let mesh = TriMesh::new(&m.vertices, normals, &m.faces, color)
            .map_err(|e| format!("bad mesh data: {e}"))?;
        out.push(LoadedMesh {
            mesh: Arc::new(mesh),
            vertices: Arc::new(m.vertices),
            faces: Arc::new(m.faces),
            path: Arc::clone(&source),
        });
    }
    Ok(out)
}

/// The drawable visuals of `arm`, meshes looked for with `paths` (each file read once).
pub fn load_visuals(arm: &(impl Kinematics + ?Sized), paths: &PackagePaths) -> Visuals {
    let names = arm.link_names();
    let mut cache: HashMap<String, Result<Vec<LoadedMesh>, String>> = HashMap::new();
    let mut out = Visuals::default();
    for v in arm.link_visuals() {
        let link_name = names.get(v.link).map_or("?", String::as_str);
        let urdf_color = v.rgba.map(|c| c.map(|x| x as f32));
        let shape = match &v.shape {
            Shape::Box { size } => PartShape::Box(*size),
            Shape::Cylinder { radius, length } => PartShape::Cylinder {
                radius: *radius,
                length: *length,
            },
            Shape::Sphere { radius } => PartShape::Sphere(*radius),
            Shape::Mesh { uri, scale } => {
                let loaded = cache
                    .entry(uri.clone())
                    .or_insert_with(|| paths.resolve(uri).and_then(|p| load_mesh(&p)));
                match loaded {
                    Ok(pieces) => {
                        for piece in pieces.iter() {
                            out.parts.push(Part {
                                link: v.link,
                                origin: v.origin,
                                rgba: urdf_color
                                    .or(piece.mesh.color())
                                    .unwrap_or_else(|| palette(v.link)),
                                shape: PartShape::Mesh {
                                    mesh: piece.clone(),
                                    scale: *scale,
                                },
                            });
                        }
                    }
                    Err(why) => out.warnings.push(format!(
                        "link \"{link_name}\": mesh \"{uri}\" is not drawn ({why}); the link is drawn as a bar"
                    )),
                }
                continue;
            }
        };
        out.parts.push(Part {
            link: v.link,
            origin: v.origin,
            shape,
            rgba: urdf_color.unwrap_or_else(|| palette(v.link)),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_uris_are_found_in_order_and_missing_ones_say_where_they_looked() {
        let root = std::env::temp_dir().join(format!("rprkin-pkg-{}", std::process::id()));
        let pkg = root.join("share").join("arm_description");
        std::fs::create_dir_all(pkg.join("meshes")).unwrap();
        std::fs::write(pkg.join("meshes/a.stl"), b"solid a\nendsolid a\n").unwrap();
        let urdf_dir = pkg.join("urdf");
        std::fs::create_dir_all(&urdf_dir).unwrap();
        std::fs::write(urdf_dir.join("arm.urdf"), b"<robot/>").unwrap();
        // Found from the folders above the URDF (a folder named like the package).
        let paths = PackagePaths::default().with_urdf_file(&urdf_dir.join("arm.urdf"));
        let found = paths
            .resolve("package://arm_description/meshes/a.stl")
            .unwrap();
        assert!(found.ends_with("arm_description/meshes/a.stl"));
        // An AMENT prefix: PREFIX/share/NAME.
        let ament = PackagePaths {
            ament_prefix_path: vec![root.clone()],
            ..PackagePaths::default()
        };
        assert!(
            ament
                .resolve("package://arm_description/meshes/a.stl")
                .is_ok()
        );
        // Relative paths come from the URDF's folder; `..` in a package URI is refused.
        assert!(paths.resolve("../meshes/a.stl").is_ok());
        assert!(paths.resolve("package://arm_description/../x").is_err());
        let err = PackagePaths::default()
            .resolve("package://nowhere/m.stl")
            .unwrap_err();
        assert!(err.contains("--package-path nowhere=DIR"), "{err}");
        assert!(
            PackagePaths::default()
                .resolve("http://example.com/m.stl")
                .is_err()
        );
        assert!(PackagePaths::parse_spec("a=b").is_ok());
        assert!(PackagePaths::parse_spec("=b").is_err());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn bad_mesh_files_are_messages_not_panics() {
        let dir = std::env::temp_dir().join(format!("rprkin-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, bytes) in [
            ("empty.stl", &b""[..]),
            (
                "junk.dae",
                &b"<COLLADA><library_geometries><geometry><mesh>"[..],
            ),
            ("junk.obj", &b"f 1 2 3\n"[..]),
            ("noext", &b"\x00\x01\x02"[..]),
        ] {
            std::fs::write(dir.join(name), bytes).unwrap();
            assert!(load_mesh(&dir.join(name)).is_err(), "{name}");
        }
        assert!(load_mesh(&dir).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
