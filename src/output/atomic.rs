//! Files that appear under their final name only when complete.
//!
//! Data goes to a hidden temporary file in the same folder, which is renamed
//! over the final name on [`AtomicFile::commit`]. A run that fails or is
//! interrupted leaves any earlier result under that name untouched.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

#[cfg(test)]
use std::os::unix::fs::FileTypeExt;

pub struct AtomicFile {
    tmp: PathBuf,
    path: PathBuf,
    writer: Option<BufWriter<File>>,
}

/// The file to write in place of `path`: the file a symbolic link points
/// to (the link stays a link), refusing anything but a regular file or a
/// name not yet taken: renaming over a device node (`/dev/null`), a FIFO
/// or a folder would replace it.
fn destination(path: &Path) -> io::Result<PathBuf> {
    let mut path = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(path),
            Err(e) => return Err(e),
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&path)?;
                path = match path.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            Ok(m) if m.is_file() => return Ok(path),
            Ok(m) => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    format!(
                        "is {}, not a regular file; stickleg will not replace it",
                        crate::files::kind_of(&m.file_type())
                    ),
                ))
            }
        }
    }
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        "too many levels of symbolic links",
    ))
}

/// Whether `path` can be written as [`write_file`] writes it: a regular
/// file or a free name (through links), in a folder that takes a new file.
/// For a long command to find out before its work, not after.
pub fn check_writable(path: &Path) -> io::Result<()> {
    let f = AtomicFile::create(path)?;
    drop(f); // never committed: the probe is removed
    Ok(())
}

impl AtomicFile {
    pub fn create(path: &Path) -> io::Result<Self> {
        let path = &destination(path)?;
        // What a killed writer of this name left is removed by the next.
        super::set::remove_stale_temporaries_of(path);
        let name = path.file_name().ok_or_else(|| {
            io::Error::new(io::ErrorKind::InvalidInput, "output path has no file name")
        })?;
        let tmp = path.with_file_name(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = File::create(&tmp)?;
        Ok(Self {
            tmp,
            path: path.to_path_buf(),
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Flushes, syncs and renames the file to its final name.
    pub fn commit(self) -> io::Result<()> {
        let path = self.path.clone();
        self.commit_as(&path)
    }

    /// As [`AtomicFile::commit`], under another name (e.g. one that says the
    /// data are partial), leaving the final name untouched.
    pub fn commit_as(mut self, path: &Path) -> io::Result<()> {
        let writer = self.writer.take().expect("commit is called once");
        let done = writer
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|file| file.sync_all())
            .and_then(|_| destination(path))
            .and_then(|path| std::fs::rename(&self.tmp, path));
        if done.is_err() {
            // Nothing half-written is left behind.
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.as_mut().expect("not committed").write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            // Never committed: discard the partial data.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_file(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_are_not_replaced_and_links_stay_links() {
        let e = write_file(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
        let dir = std::env::temp_dir().join(format!("stickleg-atomic-link-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("real.json"), b"old").unwrap();
        std::os::unix::fs::symlink("real.json", dir.join("link.json")).unwrap();
        write_file(&dir.join("link.json"), b"new").unwrap();
        assert!(std::fs::symlink_metadata(dir.join("link.json"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(dir.join("real.json")).unwrap(), b"new");
        // A failed rename (onto a folder) leaves no temporary file.
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let f = AtomicFile::create(&dir.join("x")).unwrap();
        assert!(f.commit_as(&dir.join("sub")).is_err());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left.len(), 3, "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn uncommitted_file_leaves_the_old_one_intact() {
        let dir = std::env::temp_dir().join(format!("stickleg-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.csv");
        write_file(&path, b"old\n").unwrap();
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.write_all(b"half").unwrap();
            // dropped without commit
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"old\n");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file left behind"
        );
        write_file(&path, b"new\n").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
