//! Bounded file input: every file puppetry reads (models, buffers, images, rig files,
//! scripts, suites, replays, PNGs) goes through [`read_limited`], which accepts regular
//! files only (a FIFO, device or directory is refused before it is opened, so `/dev/zero`
//! or a named pipe never blocks or fills memory) and checks the size before reading.
//!
//! The limits each input gets are named constants here, so the documentation and the
//! error messages have one source.

pub mod png;

use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest rig file (`--rig`, `puppetry rig`): 4 MiB.
pub const MAX_RIG_FILE: u64 = 4 << 20;
/// Largest Rhai script (`--script`): 4 MiB.
pub const MAX_SCRIPT_FILE: u64 = 4 << 20;
/// Largest suite file (`puppetry test`): 16 MiB.
pub const MAX_SUITE_FILE: u64 = 16 << 20;
/// Largest viewer replay file: 16 MiB.
pub const MAX_REPLAY_FILE: u64 = 16 << 20;
/// Largest PNG read by `diff` and the suite runner (goldens): 256 MiB.
pub const MAX_PNG_FILE: u64 = 256 << 20;
/// Largest BVH motion-capture file (a model given as `.bvh`): 64 MiB (hours of 60-joint
/// capture at 120 Hz; a bigger file is almost surely not one).
pub const MAX_BVH_FILE: u64 = 64 << 20;

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The path exists but is not a regular file (FIFO, device, socket, directory).
    #[error("{}: not a regular file ({kind})", path.display())]
    NotRegular {
        /// The file.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// The file is larger than the limit for its kind.
    #[error("{}: {size} bytes is over the limit of {limit} bytes for this kind of file", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        size: u64,
        /// The limit.
        limit: u64,
    },
    /// The file is not UTF-8 text (for [`read_limited_string`]).
    #[error("{}: not UTF-8 text: {source}", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// Where the first bad byte is.
        source: std::string::FromUtf8Error,
    },
    /// Any other I/O failure.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl ReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::NotRegular { path, .. }
            | Self::TooLarge { path, .. }
            | Self::NotUtf8 { path, .. }
            | Self::Io { path, .. } => path,
        }
    }
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

/// Checks that `path` is a regular file no larger than `limit` bytes and returns its size.
/// Nothing is opened, so a FIFO cannot block.
///
/// # Errors
/// [`ReadError::NotRegular`], [`ReadError::TooLarge`] or [`ReadError::Io`].
pub fn check_regular(path: &Path, limit: u64) -> Result<u64, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    regular_within(path, &meta, limit)
}

/// The one rule of [`check_regular`], on metadata already read (of the path, or of the open
/// handle): a regular file of at most `limit` bytes; its size.
fn regular_within(path: &Path, meta: &std::fs::Metadata, limit: u64) -> Result<u64, ReadError> {
    if !meta.is_file() {
        return Err(ReadError::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(meta),
        });
    }
    let size = meta.len();
    if size > limit {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size,
            limit,
        });
    }
    Ok(size)
}

/// Reads a whole regular file of at most `limit` bytes. The size is checked before the file
/// is opened and again on the open handle, and no more than `limit` bytes are ever read (a
/// file that grows while it is read is refused).
///
/// # Errors
/// [`ReadError`] naming the file.
pub fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    check_regular(path, limit)?;
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = open_for_reading(path).map_err(io)?;
    let size = regular_within(path, &file.metadata().map_err(io)?, limit)?;
    let mut out = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    // One byte past the limit tells a file that grew from one that did not.
    file.take(limit.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(io)?;
    if out.len() as u64 > limit {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            size: out.len() as u64,
            limit,
        });
    }
    Ok(out)
}

/// Opens `path` for reading without waiting: on Unix with `O_NONBLOCK`, so a path that became
/// a FIFO after [`check_regular`] looked at it (a swap between the check and the open) is
/// opened at once and then refused by the check on the open handle, instead of blocking in
/// `open` until a writer appears. Reads of a regular file ignore the flag.
fn open_for_reading(path: &Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    options.open(path)
}

/// [`read_limited`] for UTF-8 text.
///
/// # Errors
/// [`ReadError`] naming the file; [`ReadError::NotUtf8`] for bytes that are not UTF-8.
pub fn read_limited_string(path: &Path, limit: u64) -> Result<String, ReadError> {
    let bytes = read_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|source| ReadError::NotUtf8 {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("puppetry-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn reads_a_small_file_and_refuses_a_large_one() {
        let p = tmp("small.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_limited_string(&p, 5).unwrap(), "hello");
        match read_limited(&p, 4) {
            Err(ReadError::TooLarge {
                size: 5, limit: 4, ..
            }) => {}
            other => panic!("expected TooLarge, got {other:?}"),
        }
    }

    #[test]
    fn refuses_devices_directories_and_pipes_without_blocking() {
        let e = read_limited(Path::new("/dev/zero"), 1 << 20).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotRegular {
                    kind: "a character device",
                    ..
                }
            ),
            "{e}"
        );
        let e = read_limited(&std::env::temp_dir(), 1 << 20).unwrap_err();
        assert!(
            matches!(
                e,
                ReadError::NotRegular {
                    kind: "a directory",
                    ..
                }
            ),
            "{e}"
        );
        #[cfg(unix)]
        {
            let fifo = tmp("pipe");
            let _ = std::fs::remove_file(&fifo);
            let ok = std::process::Command::new("mkfifo").arg(&fifo).status();
            if ok.map(|s| s.success()).unwrap_or(false) {
                let e = read_limited(&fifo, 1 << 20).unwrap_err();
                assert!(e.to_string().contains("named pipe"), "{e}");
            } else {
                panic!("mkfifo is needed for this test");
            }
        }
    }

    /// The open itself never waits on a FIFO (what a path swapped to one between the check
    /// and the open would do): a plain `File::open` of a FIFO blocks until a writer comes.
    #[cfg(unix)]
    #[test]
    fn opening_a_fifo_does_not_block() {
        let fifo = tmp("swapped-pipe");
        let _ = std::fs::remove_file(&fifo);
        let ok = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(
            ok.map(|s| s.success()).unwrap_or(false),
            "mkfifo is needed for this test"
        );
        let (tx, rx) = std::sync::mpsc::channel();
        let path = fifo.clone();
        std::thread::spawn(move || {
            let opened = open_for_reading(&path).and_then(|f| f.metadata());
            let _ = tx.send(opened.map(|m| m.file_type().is_file()));
        });
        let opened = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("opening a FIFO blocked");
        assert_eq!(
            opened.ok(),
            Some(false),
            "the open handle is seen as not a file"
        );
    }

    #[test]
    fn names_the_file_and_rejects_bad_utf8() {
        let p = tmp("bad.txt");
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        let e = read_limited_string(&p, 10).unwrap_err();
        assert!(e.to_string().contains("bad.txt"), "{e}");
        assert!(matches!(e, ReadError::NotUtf8 { .. }));
        let e = read_limited(&tmp("missing"), 10).unwrap_err();
        assert!(e.to_string().contains("missing"));
    }
}
