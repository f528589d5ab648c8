//! Reading input files: regular files only, and no more bytes than a file of its kind needs.
//!
//! Every file the library reads (scenes, hand files, meshes, trajectories) comes through here,
//! so that a path naming a FIFO, a device or a directory is refused before it is opened (a FIFO
//! would block the reader forever, `/dev/zero` would be read until memory runs out), and a
//! file larger than its kind's cap is refused with the cap named rather than read whole.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The kinds of file read, each with its cap on bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A scene (TOML).
    Scene,
    /// A hand file (TOML).
    Hand,
    /// A mesh (OBJ or STL).
    Mesh,
    /// A trajectory (JSON).
    Trajectory,
}

impl FileKind {
    /// The most bytes a file of this kind may hold. Scenes and hands are a few kilobytes; a
    /// mesh of a million triangles is about 60 MB as OBJ; a long trajectory about 50 MB.
    #[must_use]
    pub const fn max_bytes(self) -> u64 {
        const MIB: u64 = 1 << 20;
        match self {
            FileKind::Scene | FileKind::Hand => 4 * MIB,
            FileKind::Mesh => 512 * MIB,
            FileKind::Trajectory => 1024 * MIB,
        }
    }

    /// The kind's name in messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            FileKind::Scene => "scene",
            FileKind::Hand => "hand file",
            FileKind::Mesh => "mesh",
            FileKind::Trajectory => "trajectory",
        }
    }
}

/// Reads the whole of a regular file (symlinks followed) of at most `kind.max_bytes()` bytes.
///
/// # Errors
/// [`Error::File`] for a path that is not a regular file or a file over the cap;
/// [`Error::Io`] when the operating system refuses.
pub fn read_bytes(path: &Path, kind: FileKind) -> Result<Vec<u8>> {
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    // `metadata` follows symlinks and never opens the file, so a FIFO is seen, not waited on.
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(Error::File {
            path: path.to_path_buf(),
            reason: format!("the {} is not a regular file ({})", kind.name(), describe(&meta.file_type())),
        });
    }
    let cap = kind.max_bytes();
    let too_large = || Error::File {
        path: path.to_path_buf(),
        reason: format!("the {} is larger than the {} MiB a {} may hold", kind.name(), cap >> 20, kind.name()),
    };
    if meta.len() > cap {
        return Err(too_large());
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    // The file may grow between the two calls: read one byte past the cap to see it.
    file.take(cap + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > cap {
        return Err(too_large());
    }
    Ok(bytes)
}

/// As [`read_bytes`], as UTF-8 text.
///
/// # Errors
/// As [`read_bytes`]; [`Error::File`] when the bytes are not UTF-8.
pub fn read_text(path: &Path, kind: FileKind) -> Result<String> {
    let bytes = read_bytes(path, kind)?;
    String::from_utf8(bytes).map_err(|e| Error::File {
        path: path.to_path_buf(),
        reason: format!(
            "the {} is not UTF-8 text (invalid byte at offset {})",
            kind.name(),
            e.utf8_error().valid_up_to()
        ),
    })
}

/// What a file that is not regular is, for the message.
fn describe(kind: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO";
        }
        if kind.is_char_device() || kind.is_block_device() {
            return "a device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reason(r: Result<Vec<u8>>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn reads_a_regular_file_and_refuses_directories_and_devices() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let file = dir.join("a.toml");
        std::fs::write(&file, "x = 1").unwrap();
        assert_eq!(read_text(&file, FileKind::Scene).unwrap(), "x = 1");
        let e = reason(read_bytes(dir, FileKind::Scene));
        assert!(e.contains("the scene is not a regular file (a directory)"), "{e}");
        #[cfg(unix)]
        {
            let e = reason(read_bytes(Path::new("/dev/zero"), FileKind::Mesh));
            assert!(e.contains("/dev/zero: the mesh is not a regular file (a device)"), "{e}");
            let link = dir.join("zero.obj");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            let e = reason(read_bytes(&link, FileKind::Mesh));
            assert!(e.contains("not a regular file (a device)"), "{e}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_blocking() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let fifo = dir.join("pipe.json");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success());
        if made.unwrap_or(false) {
            let e = reason(read_bytes(&fifo, FileKind::Trajectory));
            assert!(e.contains("the trajectory is not a regular file (a FIFO)"), "{e}");
        }
    }

    #[test]
    fn a_file_over_its_cap_is_refused_naming_the_cap() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let file = dir.join("big.toml");
        let f = std::fs::File::create(&file).unwrap();
        f.set_len(FileKind::Scene.max_bytes() + 1).unwrap();
        let e = reason(read_bytes(&file, FileKind::Scene));
        assert!(e.contains("the scene is larger than the 4 MiB a scene may hold"), "{e}");
    }

    #[test]
    fn text_that_is_not_utf8_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let file = dir.join("bad.toml");
        std::fs::write(&file, [b'a', 0xff, b'b']).unwrap();
        let e = read_text(&file, FileKind::Hand).unwrap_err().to_string();
        assert!(e.contains("the hand file is not UTF-8 text (invalid byte at offset 1)"), "{e}");
    }
}
