//! Reading the files a user names: regular files only, and no more than a
//! stated size, so that a FIFO, a device or `/dev/zero` given by mistake
//! (or listed in a record) is an error instead of a hang or a read without
//! end. The ground floor: it knows no model and no format.

use std::io::Read;
use std::path::Path;

/// `path` is (or links to) a regular file, checked without opening it
/// (opening a FIFO blocks until a writer comes).
pub fn check_regular(path: &Path) -> std::io::Result<std::fs::Metadata> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("not a regular file ({})", kind_of(&meta.file_type())),
        ));
    }
    Ok(meta)
}

/// The bytes of `path`, which must be (or link to) a regular file of at
/// most `max_bytes`.
pub fn read_bounded(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    check_regular(path)?;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {}", size_text(max_bytes)),
        ));
    }
    Ok(bytes)
}

/// As [`read_bounded`], as UTF-8 text (a leading byte-order mark is an
/// error that says so: it is invisible in every message otherwise).
pub fn read_text_bounded(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    let bytes = read_bounded(path, max_bytes)?;
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "starts with a UTF-8 byte-order mark (U+FEFF); save it without one",
        ));
    }
    String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// A size in words: "16 MiB", "512 kiB", "100 bytes".
pub fn size_text(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 30 && b % (1 << 30) == 0 => format!("{} GiB", b >> 30),
        b if b >= 1 << 20 && b % (1 << 20) == 0 => format!("{} MiB", b >> 20),
        b if b >= 1 << 10 && b % (1 << 10) == 0 => format!("{} kiB", b >> 10),
        b => format!("{b} bytes"),
    }
}

/// What a non-regular file is, in words.
pub fn kind_of(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a folder"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// Whether `a` and `b` name the same existing file (through links: the
/// same device and inode). `false` when either does not exist.
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_folders_and_large_files_are_refused() {
        let e = read_bounded(Path::new("/dev/zero"), 100).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let e = read_bounded(Path::new("/tmp"), 100).unwrap_err();
        assert!(e.to_string().contains("a folder"), "{e}");
        let dir = std::env::temp_dir().join(format!("stickleg-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("big");
        std::fs::write(&f, vec![b'x'; 101]).unwrap();
        let e = read_bounded(&f, 100).unwrap_err();
        assert!(e.to_string().contains("larger than 100 bytes"), "{e}");
        assert_eq!(read_bounded(&f, 101).unwrap().len(), 101);
        std::fs::write(&f, b"\xEF\xBB\xBF{}").unwrap();
        let e = read_text_bounded(&f, 100).unwrap_err();
        assert!(e.to_string().contains("byte-order mark"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
