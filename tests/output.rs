//! Where `dex solve` writes its trajectory: a file, a gzip file, standard output or nowhere,
//! and `dex verify` reading each of them.

use crate::common::{dex, dex_in, stderr, stdout, temp_dir};
use std::io::Read;

const SEED: &str = "1";

fn solve_to(dir: &std::path::Path, out: &[&str]) -> std::process::Output {
    let mut args = vec!["solve", "sphere_obstacle", "--seed", SEED, "--reproducible"];
    args.extend_from_slice(out);
    let o = dex_in(dir, &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    o
}

#[test]
fn every_destination_carries_the_same_bytes_and_verifies() {
    let dir = temp_dir("output");
    let plain = dir.path().join("plain.json");
    let gz = dir.path().join("packed.json.gz");
    solve_to(dir.path(), &["--out", plain.to_str().unwrap()]);
    solve_to(dir.path(), &["--out", gz.to_str().unwrap()]);
    let piped = solve_to(dir.path(), &["--out", "-"]);

    let plain_bytes = std::fs::read(&plain).unwrap();
    let gz_bytes = std::fs::read(&gz).unwrap();
    assert_eq!(&gz_bytes[..2], &[0x1f, 0x8b], "a .gz name gives a gzip stream");
    let mut unpacked = Vec::new();
    flate2::read::GzDecoder::new(&gz_bytes[..]).read_to_end(&mut unpacked).unwrap();
    assert_eq!(unpacked, plain_bytes, "the gzip file holds the plain file's bytes");
    assert!(gz_bytes.len() * 3 < plain_bytes.len(), "{} -> {} bytes", plain_bytes.len(), gz_bytes.len());
    // With `--out -` standard output is the file alone; the report went to standard error.
    assert_eq!(piped.stdout, plain_bytes, "standard output is the trajectory and nothing else");
    assert!(stderr(&piped).contains("sphere_obstacle (seed 1): solved"), "{}", stderr(&piped));
    assert!(stderr(&piped).contains("trajectory: standard output"), "{}", stderr(&piped));

    for file in [&plain, &gz] {
        let o = dex(&["verify", file.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}: {}{}", file.display(), stdout(&o), stderr(&o));
        assert!(stdout(&o).contains(": valid ("), "{}", stdout(&o));
    }
    // The library reads both the same way.
    let a = dexcore::trajectory::io::read_text(&plain).unwrap();
    let b = dexcore::trajectory::io::read_text(&gz).unwrap();
    assert_eq!(a, b);
}

#[test]
fn no_out_writes_nothing_and_still_reports() {
    let dir = temp_dir("no-out");
    let o = solve_to(dir.path(), &["--no-out"]);
    assert!(stdout(&o).contains("transfers"), "{}", stdout(&o));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no file was written");
    let both = dex_in(dir.path(), &["solve", "sphere", "--no-out", "--out", "x.json"]);
    assert_eq!(both.status.code(), Some(2));
    assert!(stderr(&both).contains("cannot be used with"), "{}", stderr(&both));
}

#[test]
fn broken_gzip_files_are_refused_with_their_name() {
    let dir = temp_dir("bad-gz");
    let full = dir.path().join("t.json.gz");
    solve_to(dir.path(), &["--out", full.to_str().unwrap()]);
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.json.gz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = dex(&["verify", cut.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let message = stderr(&o);
    assert!(message.contains(&format!("{}: the trajectory is not a valid gzip stream", cut.display())), "{message}");
    // Gzip of text that is not a trajectory: a parse error with its position, as for JSON.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, b"{\"format\": 3}").unwrap();
    let wrong = dir.path().join("wrong.json.gz");
    std::fs::write(&wrong, gz.finish().unwrap()).unwrap();
    let o = dex(&["verify", wrong.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("wrong.json.gz:1:"), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a dexcore-trajectory/1 file"), "{}", stderr(&o));
}
