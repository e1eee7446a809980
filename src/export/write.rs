//! Serializing a document to .glb or .gltf + .bin, atomically: everything is written to a
//! temporary file in the destination folder, fsynced, and renamed over the target, so a
//! reader (or an interrupted bake) never sees half a file and an old output survives a
//! failed write.
//!
//! The two steps are separate ([`stage`], then [`Staged::commit`]) so that a bake can
//! write every byte of a character's files first (a full disk or a read-only folder fails
//! here, with nothing touched) and only then replace the old files.

use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::Document;
use crate::export::Format;

/// Writes `doc` as a binary glTF.
pub fn write_glb(path: &Path, doc: &Document) -> std::io::Result<()> {
    stage(path, &glb_file(doc))?.commit()
}

/// A file's bytes as pieces written one after another: the document's buffer goes into
/// a file as it is, not copied into a second buffer of the file's size (a .glb at 200k
/// vertices holds ~100 MB of it).
#[derive(Debug, Default)]
pub struct FileBytes<'a> {
    pieces: Vec<Cow<'a, [u8]>>,
}

impl<'a> FileBytes<'a> {
    fn push(&mut self, piece: impl Into<Cow<'a, [u8]>>) {
        self.pieces.push(piece.into());
    }

    pub fn len(&self) -> usize {
        self.pieces.iter().map(|p| p.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn pieces(&self) -> impl Iterator<Item = &[u8]> {
        self.pieces.iter().map(|p| p.as_ref())
    }

    /// The bytes in one buffer.
    pub fn to_vec(&self) -> Vec<u8> {
        self.pieces.concat()
    }
}

impl<'a> FileBytes<'a> {
    /// The pieces of `bin`, borrowed.
    pub fn of(bin: &'a crate::io::mesh::buffer::Bin) -> Self {
        let mut file = Self::default();
        bin.pieces().for_each(|p| file.push(p));
        file
    }
}

impl From<Vec<u8>> for FileBytes<'_> {
    fn from(bytes: Vec<u8>) -> Self {
        Self {
            pieces: vec![Cow::Owned(bytes)],
        }
    }
}

impl<'a> From<&'a [u8]> for FileBytes<'a> {
    fn from(bytes: &'a [u8]) -> Self {
        Self {
            pieces: vec![Cow::Borrowed(bytes)],
        }
    }
}

/// The bytes of a .glb file: header, JSON chunk (space padded), BIN chunk (zero padded).
pub fn glb_bytes(doc: &Document) -> Vec<u8> {
    glb_file(doc).to_vec()
}

/// [`glb_bytes`] as pieces, the BIN chunk's data borrowed from `doc`.
pub fn glb_file(doc: &Document) -> FileBytes<'_> {
    let mut json = serde_json::to_vec(&doc.json).expect("JSON values always serialize");
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let bin = &doc.bin;
    let pad = (4 - bin.len() % 4) % 4;
    let bin_len = bin.len() + pad;
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut head = Vec::with_capacity(20);
    head.extend_from_slice(b"glTF");
    head.extend_from_slice(&2u32.to_le_bytes());
    head.extend_from_slice(&(total as u32).to_le_bytes());
    head.extend_from_slice(&(json.len() as u32).to_le_bytes());
    head.extend_from_slice(b"JSON");
    let mut file = FileBytes::default();
    file.push(head);
    file.push(json);
    if !bin.is_empty() {
        let mut chunk = Vec::with_capacity(8);
        chunk.extend_from_slice(&(bin_len as u32).to_le_bytes());
        chunk.extend_from_slice(b"BIN\0");
        file.push(chunk);
        bin.pieces().for_each(|p| file.push(p));
        file.push(vec![0u8; pad]);
    }
    file
}

/// The files of `doc` written as `path` in `format`, in commit order, with their bytes:
/// `[path]` for .glb; `[<stem>.bin, path]` for .gltf (the buffer first, so a .gltf on
/// disk always has its buffer).
pub fn document_files<'a>(
    path: &Path,
    doc: &'a Document,
    format: Format,
) -> Vec<(PathBuf, FileBytes<'a>)> {
    match format {
        Format::Glb => vec![(path.to_path_buf(), glb_file(doc))],
        Format::Gltf => {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("asset");
            let bin_name = format!("{stem}.bin");
            let mut json = doc.json.clone();
            json["buffers"][0]["uri"] = serde_json::json!(uri_escape(&bin_name));
            let mut text = serde_json::to_vec_pretty(&json).expect("JSON values always serialize");
            text.push(b'\n');
            vec![
                (path.with_file_name(&bin_name), FileBytes::of(&doc.bin)),
                (path.to_path_buf(), text.into()),
            ]
        }
    }
}

/// A file name as a relative URI reference: every byte but the unreserved ones
/// (RFC 3986: letters, digits, `-._~`) percent-encoded, so that `my head.bin` is
/// `my%20head.bin`, which readers decode back to the file's name.
fn uri_escape(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Writes `doc` as `path` (.gltf JSON) plus `<stem>.bin` beside it.
pub fn write_gltf(path: &Path, doc: &Document) -> std::io::Result<()> {
    let staged = document_files(path, doc, Format::Gltf)
        .iter()
        .map(|(p, bytes)| stage(p, bytes))
        .collect::<std::io::Result<Vec<_>>>()?;
    staged.into_iter().try_for_each(Staged::commit)
}

/// Temp file + fsync + rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    stage(path, &bytes.into())?.commit()
}

/// A file written in full (and fsynced) under a temporary name beside its destination,
/// not yet in place. Dropped without [`Staged::commit`], the temporary file is removed.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    path: PathBuf,
    committed: bool,
}

fn folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

fn file_name(path: &Path) -> &str {
    path.file_name().and_then(|n| n.to_str()).unwrap_or("out")
}

/// Prefix of the temporary names of `path`: `.<name>.tmp-` (the process id follows).
fn temp_prefix(path: &Path) -> String {
    format!(".{}.tmp-", file_name(path))
}

/// Writes `bytes` to a temporary file beside `path` and fsyncs it.
pub fn stage(path: &Path, bytes: &FileBytes) -> std::io::Result<Staged> {
    stage_with(path, bytes, &|_| {})
}

/// [`stage`], calling `written(n)` after each piece of `n` bytes (for progress bars).
pub fn stage_with(
    path: &Path,
    bytes: &FileBytes,
    written: &dyn Fn(u64),
) -> std::io::Result<Staged> {
    let tmp = folder(path).join(format!("{}{}", temp_prefix(path), std::process::id()));
    let staged = Staged {
        tmp,
        path: path.to_path_buf(),
        committed: false,
    };
    let mut f = std::fs::File::create(&staged.tmp)?;
    // On error `staged` is dropped and the partial file removed.
    for piece in bytes.pieces().flat_map(|p| p.chunks(1 << 20)) {
        f.write_all(piece)?;
        written(piece.len() as u64);
    }
    f.sync_all()?;
    Ok(staged)
}

impl Staged {
    /// The destination.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the temporary file over the destination and fsyncs the folder, so the
    /// rename itself survives a power cut.
    pub fn commit(mut self) -> std::io::Result<()> {
        std::fs::rename(&self.tmp, &self.path)?;
        self.committed = true;
        #[cfg(unix)]
        if let Ok(dir) = std::fs::File::open(folder(&self.path)) {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Removes temporary files of `path` left by a facebake process that no longer runs
/// (killed while writing). Only where `/proc` tells which processes run (Linux); a live
/// process's file is never touched.
pub fn remove_stale_temps(path: &Path) {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let prefix = temp_prefix(path);
    let Ok(entries) = std::fs::read_dir(folder(path)) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        let written = e.metadata().and_then(|m| m.modified()).ok();
        if !writer_may_run(pid, written) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Whether the process that wrote a temporary file named with `pid` (last written at
/// `written`) may still run. Process ids are reused (32768 of them by default, shared
/// with threads), so a number in `/proc` is not enough: it must be a process, not a
/// thread of another one (`Tgid` = the number), and it must have started before the file
/// was last written. Anything `/proc` does not say counts as running.
fn writer_may_run(pid: u32, written: Option<std::time::SystemTime>) -> bool {
    let dir = Path::new("/proc").join(pid.to_string());
    let Ok(status) = std::fs::read_to_string(dir.join("status")) else {
        return dir.exists();
    };
    let tgid = status
        .lines()
        .find_map(|l| l.strip_prefix("Tgid:"))
        .and_then(|v| v.trim().parse::<u32>().ok());
    if tgid.is_some_and(|t| t != pid) {
        return false;
    }
    match (process_start(&dir), written) {
        // One second of slack: the boot time is whole seconds.
        (Some(start), Some(w)) => start <= w + std::time::Duration::from_secs(1),
        _ => true,
    }
}

/// When the process of a `/proc/<pid>` directory started: its `starttime` (clock ticks
/// since boot, at Linux's fixed 100 per second) after the boot time of `/proc/stat`.
fn process_start(dir: &Path) -> Option<std::time::SystemTime> {
    let stat = std::fs::read_to_string(dir.join("stat")).ok()?;
    // Fields after the command name (which may hold spaces) start at field 3 (`state`);
    // `starttime` is field 22.
    let rest = &stat[stat.rfind(')')? + 1..];
    let ticks: u64 = rest.split_whitespace().nth(19)?.parse().ok()?;
    let boot: u64 = std::fs::read_to_string("/proc/stat")
        .ok()?
        .lines()
        .find_map(|l| l.strip_prefix("btime "))?
        .trim()
        .parse()
        .ok()?;
    Some(std::time::UNIX_EPOCH + std::time::Duration::from_millis(boot * 1000 + ticks * 10))
}

/// Standard base64 (RFC 4648, with or without padding); `None` on bad input.
pub fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let trimmed: &[u8] = match bytes.iter().position(|&c| c == b'=') {
        Some(p) if bytes[p..].iter().all(|&c| c == b'=') && bytes[p..].len() <= 2 => &bytes[..p],
        Some(_) => return None,
        None => &bytes,
    };
    if trimmed.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(trimmed.len() * 3 / 4);
    for chunk in trimmed.chunks(4) {
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            acc |= val(c)? << (18 - 6 * i);
        }
        let n = chunk.len() - 1;
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_uris_are_escaped() {
        assert_eq!(uri_escape("demo_head.bin"), "demo_head.bin");
        assert_eq!(uri_escape("my head#1.bin"), "my%20head%231.bin");
        assert_eq!(uri_escape("tête.bin"), "t%C3%AAte.bin");
    }

    #[test]
    fn a_glb_written_from_pieces_is_its_chunks_in_order() {
        let dir = std::env::temp_dir().join(format!("facebake-pieces-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The last buffer also shares a block (a frames bake's held frames).
        let shared: std::sync::Arc<[u8]> = (0..5000).map(|i| (i % 253) as u8).collect();
        for bin_len in [0usize, 5, 8, 5009] {
            let mut bin =
                crate::io::mesh::buffer::Bin::from((1..=bin_len.min(9) as u8).collect::<Vec<u8>>());
            if bin_len > 9 {
                bin.push_shared(&shared);
            }
            assert_eq!(bin.len(), bin_len);
            let doc = Document {
                json: serde_json::json!({ "asset": { "version": "2.0" }, "n": bin_len }),
                bin,
                quantization: None,
            };
            let path = dir.join(format!("x{bin_len}.glb"));
            write_glb(&path, &doc).unwrap();
            let got = std::fs::read(&path).unwrap();
            assert_eq!(got, glb_bytes(&doc));
            let u32_at = |i: usize| u32::from_le_bytes(got[i..i + 4].try_into().unwrap()) as usize;
            assert_eq!(&got[..4], b"glTF");
            assert_eq!(u32_at(8), got.len(), "total length");
            let json_len = u32_at(12);
            assert_eq!(json_len % 4, 0);
            let json: serde_json::Value = serde_json::from_slice(&got[20..20 + json_len]).unwrap();
            assert_eq!(json, doc.json);
            let rest = &got[20 + json_len..];
            if bin_len == 0 {
                assert!(rest.is_empty(), "no BIN chunk without a buffer");
                continue;
            }
            let chunk = u32::from_le_bytes(rest[..4].try_into().unwrap()) as usize;
            assert_eq!(
                (&rest[4..8], chunk, rest.len()),
                (&b"BIN\0"[..], bin_len.next_multiple_of(4), 8 + chunk)
            );
            assert_eq!(&rest[8..8 + bin_len], &doc.bin.to_vec()[..]);
            assert!(rest[8 + bin_len..].iter().all(|&b| b == 0), "zero padding");
            // What the lock records is the hash of the file on disk.
            assert_eq!(
                crate::core::hash::hash_pieces(glb_file(&doc).pieces()),
                crate::core::hash::hash_bytes(&got)
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_reused_process_number_does_not_keep_a_dead_writers_file() {
        if !Path::new("/proc/self/status").exists() {
            eprintln!("skipped: no /proc here");
            return;
        }
        let dir = std::env::temp_dir().join(format!("facebake-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("x.glb");
        let temp = |pid: u32| dir.join(format!("{}{pid}", temp_prefix(&out)));
        let me = std::process::id();
        // A thread's id is in /proc too: it is not a process, so its number's file is stale.
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let worker = std::thread::spawn(move || rx.recv().ok());
        let tid: u32 = std::fs::read_dir("/proc/self/task")
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
            .find(|&t| t != me)
            .expect("the spawned thread");
        std::fs::write(temp(tid), b"dead writer").unwrap();
        // Our own file, written now: a live writer, kept.
        std::fs::write(temp(me), b"live writer").unwrap();
        remove_stale_temps(&out);
        assert!(!temp(tid).exists(), "a thread id kept a stale file");
        assert!(temp(me).exists(), "a live writer's file was removed");
        // The same number, but the file is older than the process: the number was reused.
        let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
        std::fs::File::options()
            .write(true)
            .open(temp(me))
            .unwrap()
            .set_modified(hour_ago)
            .unwrap();
        remove_stale_temps(&out);
        assert!(
            !temp(me).exists(),
            "a reused process number kept a stale file"
        );
        tx.send(()).unwrap();
        worker.join().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn base64_round_values() {
        assert_eq!(super::base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(super::base64_decode("aGVsbG8h").unwrap(), b"hello!");
        assert!(super::base64_decode("a$==").is_none());
    }
}
