//! Reading and writing trajectory files, plain or gzip-compressed.
//!
//! A file is `dexcore-trajectory/1` JSON, either as it is or compressed by gzip (RFC 1952, any
//! compression level). Readers tell the two apart by the gzip magic bytes, not by the file
//! name, so a renamed file still reads; writers compress when the file name ends in `.gz`.
//! Decompressed text is held to the same cap as a plain trajectory file, so a small
//! compressed file cannot expand without bound.

use std::io::{BufWriter, Read, Write};
use std::path::Path;

use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;

use super::format::TrajectoryFile;
use crate::error::{Error, Result};
use crate::files::{read_bytes, FileKind};

/// The first two bytes of every gzip stream.
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// How a trajectory is written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// Compact JSON.
    #[default]
    Json,
    /// Compact JSON compressed by gzip.
    Gzip,
}

impl Encoding {
    /// Gzip for a file name ending in `.gz`, JSON otherwise.
    #[must_use]
    pub fn for_path(path: &Path) -> Encoding {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz")) {
            Encoding::Gzip
        } else {
            Encoding::Json
        }
    }
}

/// The JSON text of the trajectory file at `path`, decompressed if it is gzip.
///
/// # Errors
/// As [`read_bytes`]; [`Error::File`] for a broken gzip stream, decompressed text over the
/// trajectory cap, or text that is not UTF-8.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path, FileKind::Trajectory)?;
    let refuse = |reason: String| Error::File { path: path.to_path_buf(), reason };
    let bytes = if bytes.starts_with(&GZIP_MAGIC) {
        gunzip(&bytes, FileKind::Trajectory.max_bytes()).map_err(refuse)?
    } else {
        bytes
    };
    String::from_utf8(bytes).map_err(|e| {
        refuse(format!("the trajectory is not UTF-8 text (invalid byte at offset {})", e.utf8_error().valid_up_to()))
    })
}

/// Decompresses a gzip stream (every member, as `gzip -d` does) of at most `cap` bytes.
fn gunzip(bytes: &[u8], cap: u64) -> std::result::Result<Vec<u8>, String> {
    let mut text = Vec::with_capacity(bytes.len().saturating_mul(8).min(cap as usize));
    // One byte past the cap tells an over-long stream from one exactly at it.
    MultiGzDecoder::new(bytes)
        .take(cap + 1)
        .read_to_end(&mut text)
        .map_err(|e| format!("the trajectory is not a valid gzip stream: {e}"))?;
    if text.len() as u64 > cap {
        let size = if cap >= 1 << 20 { format!("{} MiB", cap >> 20) } else { format!("{cap} bytes") };
        return Err(format!("the trajectory decompresses to more than the {size} a trajectory may hold"));
    }
    Ok(text)
}

/// Writes `file` to `out` in `encoding`, streamed through a buffer (no copy of the whole
/// text is held); `out` need not be buffered.
///
/// # Errors
/// When `out` fails; serialisation itself cannot fail (the file holds only numbers, strings
/// and arrays).
pub fn write_to(file: &TrajectoryFile, out: impl Write, encoding: Encoding) -> std::io::Result<()> {
    const BUFFER: usize = 1 << 16;
    match encoding {
        Encoding::Json => {
            let mut buffered = BufWriter::with_capacity(BUFFER, out);
            serde_json::to_writer(&mut buffered, file).map_err(std::io::Error::other)?;
            buffered.flush()
        }
        Encoding::Gzip => {
            // Level 1: trajectories are highly repetitive numbers, so the fastest level already
            // gives most of the saving and keeps writing a small part of a solve.
            let gz = GzEncoder::new(BufWriter::with_capacity(BUFFER, out), flate2::Compression::fast());
            let mut buffered = BufWriter::with_capacity(BUFFER, gz);
            serde_json::to_writer(&mut buffered, file).map_err(std::io::Error::other)?;
            let gz = buffered.into_inner().map_err(std::io::IntoInnerError::into_error)?;
            gz.finish()?.flush()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gzip_is_told_by_its_bytes_and_the_cap_holds_after_decompression() {
        let mut gz = GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(b"{\"a\": 1}").unwrap();
        let bytes = gz.finish().unwrap();
        assert_eq!(gunzip(&bytes, 8).unwrap(), b"{\"a\": 1}");
        let e = gunzip(&bytes, 7).unwrap_err();
        assert_eq!(e, "the trajectory decompresses to more than the 7 bytes a trajectory may hold");
        // A truncated stream is an error, not a short text.
        let e = gunzip(&bytes[..bytes.len() - 4], 8).unwrap_err();
        assert!(e.starts_with("the trajectory is not a valid gzip stream"), "{e}");
    }

    #[test]
    fn the_encoding_follows_the_file_name() {
        assert_eq!(Encoding::for_path(Path::new("a.json.gz")), Encoding::Gzip);
        assert_eq!(Encoding::for_path(Path::new("a.JSON.GZ")), Encoding::Gzip);
        assert_eq!(Encoding::for_path(Path::new("a.json")), Encoding::Json);
        assert_eq!(Encoding::for_path(Path::new("gz")), Encoding::Json);
    }
}
