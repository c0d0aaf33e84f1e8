//! Outputs that appear whole or not at all: write aside, then rename.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::{RenderError, Result};

/// A path beside `path` for writing before the rename: `.NAME.tmp-PID`.
pub fn temp_beside(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `path` through `write` into a temporary file, renamed over `path` on success and removed on failure.
pub(crate) fn write_file(path: &Path, write: impl FnOnce(File) -> Result<()>) -> Result<()> {
    let tmp = temp_beside(path);
    let result = File::create(&tmp)
        .map_err(|e| RenderError::io(&tmp, e))
        .and_then(write)
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| RenderError::io(path, e)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Replaces the folder `dst` by the finished folder `src` (an earlier `dst` is removed only once `src` is complete).
pub(crate) fn replace_dir(src: &Path, dst: &Path) -> Result<()> {
    if dst.exists() {
        let old = dst.with_file_name(format!(
            ".{}.old-{}",
            dst.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            std::process::id()
        ));
        std::fs::rename(dst, &old).map_err(|e| RenderError::io(dst, e))?;
        if let Err(e) = std::fs::rename(src, dst) {
            // Put the earlier folder back.
            let _ = std::fs::rename(&old, dst);
            return Err(RenderError::io(dst, e));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    } else {
        std::fs::rename(src, dst).map_err(|e| RenderError::io(dst, e))
    }
}
