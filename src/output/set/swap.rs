//! The file-system steps of a swap: absolute paths, directory syncs, the atomic exchange and carrying a user's own files across.

use super::{io, read_manifest, record_of, records, unlisted, BeginError, Manifest, Path, PathBuf};

pub(super) fn absolute(target: &Path) -> Result<PathBuf, BeginError> {
    if target.exists() {
        return target.canonicalize().map_err(BeginError::Create);
    }
    let name = target
        .file_name()
        .filter(|n| *n != "." && *n != "..")
        .ok_or(BeginError::NoName)?;
    let parent = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).map_err(BeginError::Create)?;
    Ok(parent
        .canonicalize()
        .map_err(BeginError::Create)?
        .join(name))
}

pub(super) fn sync_dir(dir: &Path) -> io::Result<()> {
    std::fs::File::open(dir)?.sync_all()
}

/// Hard-links the files of `old` that belong to no set into `new` (same
/// relative path), so that the swap does not take them away; top-level
/// entries `drop` names are left behind (and go with the old set).
pub(super) fn carry_foreign(
    old: &Path,
    new: &Path,
    drop: &dyn Fn(&Path) -> bool,
) -> io::Result<()> {
    let listed: Manifest = record_of(old)
        .and_then(|r| read_manifest(old, r).ok())
        .unwrap_or_default();
    let ours = |rel: &str| {
        let top = rel.split('/').next().unwrap_or(rel);
        records().any(|r| r == top)
            || listed.contains_key(rel)
            || listed.keys().any(|k| k.starts_with(&format!("{top}/")))
    };
    fn walk(
        from: &Path,
        to: &Path,
        prefix: &str,
        ours: &dyn Fn(&str) -> bool,
        drop: &dyn Fn(&Path) -> bool,
    ) -> io::Result<()> {
        for e in std::fs::read_dir(from)?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let rel = format!("{prefix}{name}");
            if unlisted(&name) || ours(&rel) || (prefix.is_empty() && drop(&e.path())) {
                continue;
            }
            let dst = to.join(&name);
            if e.file_type()?.is_dir() {
                std::fs::create_dir_all(&dst)?;
                std::fs::set_permissions(&dst, e.metadata()?.permissions())?;
                walk(&e.path(), &dst, &format!("{rel}/"), ours, drop)?;
            } else if !dst.exists() {
                std::fs::hard_link(e.path(), &dst)
                    .or_else(|_| std::fs::copy(e.path(), &dst).map(|_| ()))?;
            }
        }
        Ok(())
    }
    walk(old, new, "", &ours, drop)
}

/// Exchanges two paths atomically (Linux renameat2 RENAME_EXCHANGE,
/// through rustix's safe binding).
pub(super) fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(io::Error::from)
}
