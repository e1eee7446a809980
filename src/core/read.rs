//! Reading an input file: a regular file only (not a directory, a FIFO or a device such
//! as `/dev/zero`, symlinks followed), no larger than the limit of its kind, checked
//! before a byte of it is read. Every reader of a user's file reads through here.
//!
//! The errors are `std::io::Error`s whose message says what is wrong (`is a FIFO (named
//! pipe), not a regular file`, `is 3.0 GiB, more than the 2 GiB a mesh file may be`), so
//! that each caller wraps them with the path and key it already names.

use std::fs::File;
use std::io::{ErrorKind, Read};
use std::path::Path;

/// The largest file of a kind, and the kind as messages name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    pub bytes: u64,
    pub what: &'static str,
}

const GIB: u64 = 1 << 30;
const MIB: u64 = 1 << 20;

/// A target mesh (.gltf, .glb, .obj) and each external buffer of a .gltf: 2 GiB.
pub const MESH: Limit = Limit {
    bytes: 2 * GIB,
    what: "a mesh file",
};
/// An image a .gltf target refers to by file, embedded in the bake: 2 GiB.
pub const IMAGE: Limit = Limit {
    bytes: 2 * GIB,
    what: "an image",
};
/// A mocap file (.trc, .c3d, .csv, .tsv): 2 GiB.
pub const MOCAP: Limit = Limit {
    bytes: 2 * GIB,
    what: "a mocap file",
};
/// A recipe, an eval or capture recipe, a marker map, a lock file: 64 MiB.
pub const TEXT: Limit = Limit {
    bytes: 64 * MIB,
    what: "a recipe, marker map or lock file",
};
/// An output a lock file lists, hashed by `verify` (read in pieces, never whole): 16 GiB.
pub const OUTPUT: Limit = Limit {
    bytes: 16 * GIB,
    what: "a baked output",
};

/// An open input file of a known size, read up to its limit.
pub struct Input {
    file: File,
    len: u64,
    limit: Limit,
    head: Vec<u8>,
}

/// Opens `path` for reading after checking (without opening it, so a FIFO does not
/// block) that it is a regular file within `limit`.
pub fn open(path: &Path, limit: Limit) -> std::io::Result<Input> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            ErrorKind::InvalidInput,
            format!("{}, not a regular file", kind_of(&meta.file_type())),
        ));
    }
    check_len(meta.len(), limit)?;
    let file = File::open(path)?;
    Ok(Input {
        file,
        len: meta.len(),
        limit,
        head: Vec::new(),
    })
}

/// The whole of `path` (see [`open`]).
pub fn read(path: &Path, limit: Limit) -> std::io::Result<Vec<u8>> {
    open(path, limit)?.read_all()
}

/// The whole of `path` as UTF-8 text (see [`open`]).
pub fn read_string(path: &Path, limit: Limit) -> std::io::Result<String> {
    String::from_utf8(read(path, limit)?).map_err(|_| {
        std::io::Error::new(ErrorKind::InvalidData, "stream did not contain valid UTF-8")
    })
}

impl Input {
    /// The file's size as its metadata gave it.
    pub fn len(&self) -> u64 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The first `n` bytes (fewer when the file is shorter), to check a header by before
    /// the rest is read. [`Input::read_all`] still returns them.
    pub fn head(&mut self, n: usize) -> std::io::Result<&[u8]> {
        if self.head.len() < n {
            let want = (n - self.head.len()) as u64;
            (&mut self.file).take(want).read_to_end(&mut self.head)?;
        }
        Ok(&self.head[..n.min(self.head.len())])
    }

    /// Everything, the head included. A file that grew past its limit since it was
    /// opened is refused, not read on.
    pub fn read_all(mut self) -> std::io::Result<Vec<u8>> {
        let mut bytes = std::mem::take(&mut self.head);
        bytes.reserve_exact((self.len as usize).saturating_sub(bytes.len()));
        let room = (self.limit.bytes + 1).saturating_sub(bytes.len() as u64);
        (&mut self.file).take(room).read_to_end(&mut bytes)?;
        check_len(bytes.len() as u64, self.limit)?;
        Ok(bytes)
    }

    /// Feeds the whole file to `f` in pieces of at most 1 MiB (for hashing a file
    /// without holding it).
    pub fn for_each_piece(mut self, mut f: impl FnMut(&[u8])) -> std::io::Result<()> {
        f(&self.head);
        let mut buf = vec![0u8; MIB as usize];
        let mut total = self.head.len() as u64;
        loop {
            let n = match self.file.read(&mut buf) {
                Ok(0) => return Ok(()),
                Ok(n) => n,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            total += n as u64;
            check_len(total, self.limit)?;
            f(&buf[..n]);
        }
    }
}

/// What `path` is when it exists but is not a regular file (`is a FIFO (named pipe)`,
/// `is a directory`…), symlinks followed; None for a regular file or nothing there.
pub fn not_regular(path: &Path) -> Option<&'static str> {
    let meta = std::fs::metadata(path).ok()?;
    (!meta.is_file()).then(|| kind_of(&meta.file_type()))
}

fn check_len(len: u64, limit: Limit) -> std::io::Result<()> {
    if len <= limit.bytes {
        return Ok(());
    }
    Err(std::io::Error::new(
        ErrorKind::FileTooLarge,
        format!(
            "is {}, more than the {} {} may be",
            size(len),
            size(limit.bytes),
            limit.what
        ),
    ))
}

/// `2 GiB`, `64 MiB`, `3.5 GiB`, `900 bytes`.
fn size(bytes: u64) -> String {
    let unit = |u: u64, name: &str| {
        if bytes.is_multiple_of(u) {
            format!("{} {name}", bytes / u)
        } else {
            format!("{:.1} {name}", bytes as f64 / u as f64)
        }
    };
    if bytes >= GIB {
        unit(GIB, "GiB")
    } else if bytes >= MIB {
        unit(MIB, "MiB")
    } else {
        format!("{bytes} bytes")
    }
}

fn kind_of(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "is a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "is a character device (such as /dev/zero)";
        }
        if t.is_block_device() {
            return "is a block device";
        }
        if t.is_socket() {
            return "is a socket";
        }
    }
    if t.is_dir() {
        "is a directory"
    } else {
        "is not a file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(size(2 * GIB), "2 GiB");
        assert_eq!(size(64 * MIB), "64 MiB");
        assert_eq!(size(3 * GIB + GIB / 2), "3.5 GiB");
        assert_eq!(size(900), "900 bytes");
    }

    #[test]
    fn refuses_past_the_limit_and_what_is_not_a_file() {
        let dir = std::env::temp_dir().join(format!("facebake-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("x.txt");
        std::fs::write(&f, b"hello world").unwrap();
        let small = Limit {
            bytes: 5,
            what: "a test file",
        };
        let e = read(&f, small).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::FileTooLarge);
        assert!(
            e.to_string()
                .contains("is 11 bytes, more than the 5 bytes a test file may be")
        );
        let mut input = open(&f, TEXT).unwrap();
        assert_eq!(input.head(5).unwrap(), b"hello");
        assert_eq!(input.head(50).unwrap(), b"hello world");
        assert_eq!(input.read_all().unwrap(), b"hello world");
        let mut pieces = Vec::new();
        let mut input = open(&f, TEXT).unwrap();
        input.head(3).unwrap();
        input
            .for_each_piece(|p| pieces.extend_from_slice(p))
            .unwrap();
        assert_eq!(pieces, b"hello world");
        let e = read(&dir, TEXT).unwrap_err();
        assert!(
            e.to_string().contains("is a directory, not a regular file"),
            "{e}"
        );
        #[cfg(unix)]
        {
            let e = read(Path::new("/dev/zero"), TEXT).unwrap_err();
            assert!(e.to_string().contains("is a character device"), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
