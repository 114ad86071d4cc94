//! Atomic log files: a hidden temporary file beside the output, written, synced and renamed
//! over it once complete (removed on any error), the free-space check before a write, and
//! the cleaning of leftovers.

use crate::{LogError, LogStats};
use mcap::McapError;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// `write` a log through a temporary file beside `path`, renamed over it once complete
/// and synced; on any error the temporary file is removed and `path` left untouched.
///
/// `needed`: the log's estimated size (bytes). When the output's file system reports less
/// free space than that, nothing is created: [`LogError::NoRoom`]. A disk that fills up
/// during the write anyway is [`LogError::NoSpace`].
pub(crate) fn with_temp_file<R>(
    path: &Path,
    needed: u64,
    write: impl FnOnce(BufWriter<LogFile>) -> Result<(BufWriter<LogFile>, LogStats, R), LogError>,
) -> Result<(LogStats, R), LogError> {
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = dir_of(path);
    if let Some(free) = free_bytes(&dir).filter(|&free| needed > free) {
        return Err(LogError::NoRoom {
            path: path.to_path_buf(),
            needed,
            free,
        });
    }
    let written = (|| {
        let temp = part_file_beside(path).map_err(io)?;
        let file = LogFile::new(temp.as_file().try_clone().map_err(io)?);
        let (file, stats, r) = write(BufWriter::with_capacity(1 << 20, file))?;
        let file = file.into_inner().map_err(|e| io(e.into_error()))?.file;
        file.sync_all().map_err(io)?;
        let bytes = file.metadata().map_err(io)?.len();
        temp.persist(path).map_err(|e| io(e.error))?;
        Ok((LogStats { bytes, ..stats }, r))
    })();
    // the temporary file is gone (dropped) by now, whatever happened
    written.map_err(|e| {
        if is_storage_full(&e) {
            LogError::NoSpace {
                path: path.to_path_buf(),
            }
        } else {
            e
        }
    })
}

/// Whether `e` is a write that failed because the file system is full (or the user's
/// quota is used up), however the writer wrapped it.
fn is_storage_full(e: &LogError) -> bool {
    let io = match e {
        LogError::Io { source, .. } | LogError::Mcap(McapError::Io(source)) => source,
        _ => return false,
    };
    matches!(
        io.kind(),
        std::io::ErrorKind::StorageFull | std::io::ErrorKind::QuotaExceeded
    )
}

/// The directory `path` is written in (`.` for a bare file name).
fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Free bytes for an unprivileged user on the file system of `dir`, or of its nearest
/// existing ancestor (the write creates the missing ones); `None` where unknown (not
/// Linux, or the file system does not say).
pub(crate) fn free_bytes(dir: &Path) -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        // a relative path's last ancestor is "" (the working directory), which is not
        // `is_dir` itself
        let here = |d: &Path| {
            if d.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                d.to_path_buf()
            }
        };
        let existing = dir.ancestors().map(here).find(|d| d.is_dir())?;
        let fs = rustix::fs::statvfs(&existing).ok()?;
        Some(fs.f_bavail.saturating_mul(fs.f_frsize))
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = dir;
        None
    }
}

/// Bytes of a log file handed to the kernel's writeback at a time.
const WRITEBACK_BYTES: u64 = 1 << 20;

/// A log file being written. On Linux every [`WRITEBACK_BYTES`] written are handed to the
/// kernel's writeback at once (`posix_fadvise(POSIX_FADV_DONTNEED)` starts it without
/// waiting), so the disk writes overlap the run and the `fsync` that ends the write waits
/// for the last of them only, not for the whole file (`antx_circle`'s 4.8 MB log on this
/// project's 2-core machine, 2026-12-22, `strace -T`, medians of 8: the `fsync` took
/// 10.5 ms instead of 13.9 ms). Elsewhere a plain file.
pub(crate) struct LogFile {
    file: File,
    /// Stream position.
    pos: u64,
    /// One past the last byte written.
    end: u64,
    /// Where the bytes not yet handed to writeback start.
    pending: u64,
}

impl LogFile {
    fn new(file: File) -> Self {
        Self {
            file,
            pos: 0,
            end: 0,
            pending: 0,
        }
    }

    /// Start the writeback of the bytes written since the last call (a hint: errors are
    /// the final `fsync`'s to report).
    fn start_writeback(&mut self) {
        #[cfg(target_os = "linux")]
        {
            let _ = rustix::fs::fadvise(
                &self.file,
                self.pending,
                std::num::NonZeroU64::new(self.end - self.pending),
                rustix::fs::Advice::DontNeed,
            );
        }
        self.pending = self.end;
    }
}

impl Write for LogFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.pos += n as u64;
        self.end = self.end.max(self.pos);
        if self.end - self.pending >= WRITEBACK_BYTES {
            self.start_writeback();
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Seek for LogFile {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        self.pos = self.file.seek(to)?;
        Ok(self.pos)
    }
}

/// How old a leftover temporary file must be before a new write beside it removes it: a
/// live write's file is younger (it is renamed or removed as soon as the write ends).
pub const STALE_PART_AGE: std::time::Duration = std::time::Duration::from_secs(3600);

/// An empty temporary file `.NAME.XXXXXX.part` in the directory of `path` (created if
/// missing), for a writer to rename over `path` once complete; mode 0666 less the umask on
/// Unix. Every temporary file of the project is such a hidden `.part` file, so none can be
/// taken for an output (no `*.mcap`, `*.png` or `*.csv` matches it); leftovers of a killed
/// write to the same `path` (`.NAME.*.part`) older than [`STALE_PART_AGE`] are removed first.
pub fn part_file_beside(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = dir_of(path);
    std::fs::create_dir_all(&dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let prefix = format!(".{name}.");
    remove_stale_parts(&dir, &prefix);
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".part");
    #[cfg(unix)]
    {
        // An output is an ordinary file (0666 less the umask), not tempfile's private 0600.
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(&dir)
}

/// Remove `dir/{prefix}*.part` files older than [`STALE_PART_AGE`] (best effort).
fn remove_stale_parts(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if !(name.starts_with(prefix) && name.ends_with(".part")) {
            continue;
        }
        let old = entry
            .metadata()
            .ok()
            .filter(std::fs::Metadata::is_file)
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_PART_AGE);
        if old {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}
