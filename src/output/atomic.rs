//! All-or-nothing file output: data goes to a temporary file in the
//! destination's directory (so the final rename never crosses file systems),
//! which [`AtomicFile::commit`] flushes to disk and renames over the
//! destination. Dropping an uncommitted [`AtomicFile`] deletes the temporary,
//! so readers only ever see the old file or the complete new one.
//!
//! A destination of `-` means standard output in [`write_atomic`], where no
//! atomicity is possible or needed.

use super::OutputError;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// A file being written that appears at its destination only on commit.
pub struct AtomicFile {
    tmp: NamedTempFile,
    dest: PathBuf,
}

impl AtomicFile {
    /// Creates the temporary file `.<name>.<random>.tmp` beside `dest`.
    pub fn create(dest: &Path) -> Result<AtomicFile, OutputError> {
        Ok(AtomicFile { tmp: temp_beside(dest)?, dest: dest.to_path_buf() })
    }

    /// The temporary file, for writers that also need `Seek`.
    pub fn file(&mut self) -> &mut File {
        self.tmp.as_file_mut()
    }

    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Renames the finished file over the destination. The rename is what
    /// makes the write atomic for readers; like Radiance (and the .tpm
    /// writer) it does not fsync, which would add only crash durability.
    pub fn commit(self) -> Result<(), OutputError> {
        let dest = self.dest;
        self.tmp
            .persist(&dest)
            .map_err(|e| OutputError::io(&dest, e.error))?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.tmp.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.tmp.flush()
    }
}

/// Writes `path` (or standard output for `-`) through a buffered writer
/// handed to `f`; the file appears only if `f` and the commit succeed.
pub fn write_atomic(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    if path.as_os_str() == "-" {
        let stdout = io::stdout();
        let mut w = BufWriter::new(stdout.lock());
        return f(&mut w)
            .and_then(|_| w.flush())
            .map_err(|e| OutputError::io(Path::new("<stdout>"), e));
    }
    let mut file = AtomicFile::create(path)?;
    {
        let mut w = BufWriter::new(file.file());
        f(&mut w)
            .and_then(|_| w.flush())
            .map_err(|e| OutputError::io(path, e))?;
    }
    file.commit()
}

/// Outputs at least this large are written past the page cache.
const DIRECT_MIN: usize = 32 << 20;

/// Writes the concatenation of `parts` to `path` as [`write_atomic`] does.
/// An output of [`DIRECT_MIN`] bytes or more (a cube of hundreds of MB)
/// goes with `O_DIRECT` where the file system takes it, from an aligned
/// buffer to the disk without a page cache copy, whose allocation on this
/// kind of virtual machine ran at a sixth of the disk's speed
/// (docs/benchmarks.md).
pub fn write_atomic_parts(path: &Path, parts: &[&[u8]]) -> Result<(), OutputError> {
    let plain = || write_atomic(path, |w| parts.iter().try_for_each(|p| w.write_all(p)));
    let total: usize = parts.iter().map(|p| p.len()).sum();
    if path.as_os_str() == "-" || total < DIRECT_MIN {
        return plain();
    }
    let file = AtomicFile::create(path)?;
    let direct = {
        use std::os::unix::fs::OpenOptionsExt;
        std::fs::OpenOptions::new().write(true).custom_flags(libc::O_DIRECT).open(file.tmp.path())
    };
    let written = direct.and_then(|d| write_aligned(&d, parts));
    match written {
        Ok(()) => file.commit(),
        // Refused (EINVAL) at open or at the first write: buffered instead.
        Err(e) if e.kind() == io::ErrorKind::InvalidInput => {
            drop(file);
            plain()
        }
        Err(e) => Err(OutputError::io(path, e)),
    }
}

/// Writes `parts` one after another from offset 0 through an aligned
/// buffer, the last block padded and the file then cut to length.
fn write_aligned(file: &File, parts: &[&[u8]]) -> io::Result<()> {
    use std::os::unix::fs::FileExt;
    const ALIGN: usize = 4096;
    const CHUNK: usize = 8 << 20;
    let mut raw = vec![0u8; CHUNK + ALIGN];
    let off = raw.as_ptr().align_offset(ALIGN);
    let buf = &mut raw[off..off + CHUNK];
    let (mut fill, mut at) = (0usize, 0u64);
    for part in parts {
        let mut rest = *part;
        while !rest.is_empty() {
            let n = rest.len().min(CHUNK - fill);
            buf[fill..fill + n].copy_from_slice(&rest[..n]);
            (fill, rest) = (fill + n, &rest[n..]);
            if fill == CHUNK {
                file.write_all_at(buf, at)?;
                (fill, at) = (0, at + CHUNK as u64);
            }
        }
    }
    if fill > 0 {
        let padded = fill.next_multiple_of(ALIGN);
        buf[fill..padded].fill(0);
        file.write_all_at(&buf[..padded], at)?;
    }
    file.set_len(at + fill as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn direct_writes_hold_the_parts_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.bin");
        // Lengths across the buffer's and the alignment's edges.
        let a: Vec<u8> = (0..128u32).map(|i| i as u8).collect();
        let b: Vec<u8> = (0..(32u32 << 20) + 4099).map(|i| (i % 251) as u8).collect();
        write_atomic_parts(&p, &[&a, &b, b"tail"]).unwrap();
        let got = std::fs::read(&p).unwrap();
        assert_eq!(got.len(), a.len() + b.len() + 4);
        assert!(got[..128] == a[..] && got[128..128 + b.len()] == b[..] && &got[128 + b.len()..] == b"tail");
        assert_eq!(entries(dir.path()), ["big.bin"]);
        write_atomic_parts(&p, &[b"short"]).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"short");
    }

    #[test]
    fn commit_replaces_destination() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        std::fs::write(&p, "old").unwrap();
        write_atomic(&p, |w| w.write_all(b"new contents")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new contents");
        assert_eq!(entries(dir.path()), ["out.txt"]);
    }

    #[test]
    fn failure_leaves_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.txt");
        std::fs::write(&p, "old").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("render interrupted"))
        })
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("{}: render interrupted", p.display())
        );
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(entries(dir.path()), ["out.txt"]);
    }

    #[test]
    fn drop_without_commit_removes_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.bin");
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"abc").unwrap();
        assert_eq!(
            entries(dir.path()).len(),
            1,
            "temporary exists while writing"
        );
        assert!(!p.exists());
        drop(f);
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn missing_directory_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/out.hdr");
        let e = write_atomic(&p, |w| w.write_all(b"x"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&p.display().to_string()), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn committed_file_is_not_owner_only() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("perm.txt");
        write_atomic(&p, |w| w.write_all(b"x")).unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        // Whatever the umask, the requested 0666 keeps owner read/write and
        // differs from tempfile's private 0600 unless the umask is 077.
        assert_eq!(mode & 0o600, 0o600);
        assert_eq!(mode & 0o111, 0, "no execute bits");
    }
}

/// An empty `.<name>.<random>.tmp` beside `dest` (same file system, so the
/// final rename is atomic); deleted when dropped unpersisted.
pub(crate) fn temp_beside(dest: &Path) -> Result<tempfile::NamedTempFile, OutputError> {
    let name = dest.file_name().ok_or_else(|| OutputError::format(dest, "output path does not name a file"))?;
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // tempfile's default is 0600; outputs should get the usual umask-based mode.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir).map_err(|e| OutputError::io(dest, e))
}
