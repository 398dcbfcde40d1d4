//! The one way ecolap writes a file: the bytes go to a temporary file in the same
//! folder, which is synced and then renamed over the target, so a reader (or a
//! writer killed half-way) only ever sees the old file or the new one.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written: the path and the cause.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write file: {source}")]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically (temporary file beside it, then a rename).
/// On failure the temporary file is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let fail = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        fail(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path has no file name",
        ))
    })?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written.and_then(|_| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    Ok(())
}

/// Encodes an image as PNG and writes it atomically.
pub fn write_png(path: &Path, img: &image::RgbaImage) -> Result<(), WriteError> {
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::other(format!("encoding PNG: {e}")),
        })?;
    write_atomic(path, &png.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("ecolap-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.txt");
        write_atomic(&p, b"old").unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "only the target remains");
        let e = write_atomic(&dir.join("missing/out.txt"), b"x").unwrap_err();
        assert!(e.to_string().contains("missing/out.txt"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
