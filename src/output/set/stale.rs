//! stickleg's own leftovers: temporary files, staging folders and the
//! write probe, recognised by their exact name pattern (never by a leading
//! dot alone, which a user's `.git/` or `.venv/` has too), and the cleanup
//! of those whose process no longer runs.

use super::Path;

pub(super) fn pid_running(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

/// The pid of a name stickleg gives a file or folder while it writes, when
/// `name` is exactly one of these:
/// - `.<file>.tmp-<pid>` or `.<file>.tmp-<pid>.<ext>` (a file written whole),
/// - `.<folder>.staging-<pid>-<n>` (a result folder being written),
/// - `.stickleg-write-test-<pid>` (the probe of a folder's permissions).
///
/// `None` for every other name, hidden or not.
pub fn own_temporary(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    if let Some(pid) = rest.strip_prefix("stickleg-write-test-") {
        return digits(pid);
    }
    if let Some(at) = rest.rfind(".staging-") {
        let (base, tail) = (&rest[..at], &rest[at + ".staging-".len()..]);
        let (pid, n) = tail.split_once('-')?;
        digits(n)?;
        return if base.is_empty() { None } else { digits(pid) };
    }
    let at = rest.rfind(".tmp-")?;
    let (base, tail) = (&rest[..at], &rest[at + ".tmp-".len()..]);
    let pid = match tail.split_once('.') {
        Some((pid, ext)) if !ext.is_empty() && ext.bytes().all(|b| b.is_ascii_alphanumeric()) => {
            pid
        }
        Some(_) => return None,
        None => tail,
    };
    if base.is_empty() {
        return None;
    }
    digits(pid)
}

/// `s` as a pid when it is a non-empty run of ASCII digits.
fn digits(s: &str) -> Option<u32> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// Removes what processes no longer running left of `path`'s own
/// temporary names in its folder (`.<name>.tmp-<pid>…`); says so on stderr.
/// For a single file written whole, such as an SBML export.
pub fn remove_stale_temporaries_of(path: &Path) {
    let (Some(parent), Some(base)) = (path.parent(), path.file_name()) else {
        return;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let prefix = format!(".{}.tmp-", base.to_string_lossy());
    remove_dead(parent, &|name| name.starts_with(&prefix));
}

/// Removes the entries of `dir` that are stickleg's own temporary names of
/// a process no longer running and that `select` picks.
fn remove_dead(dir: &Path, select: &dyn Fn(&str) -> bool) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !select(&name) {
            continue;
        }
        let Some(pid) = own_temporary(&name).filter(|&p| !pid_running(p)) else {
            continue;
        };
        let removed = if e.file_type().is_ok_and(|t| t.is_dir()) {
            std::fs::remove_dir_all(e.path())
        } else {
            std::fs::remove_file(e.path())
        };
        if removed.is_ok() {
            eprintln!(
                "note: removed {}, left by process {pid} (no longer running)",
                e.path().display()
            );
        }
    }
}

/// Removes staging folders next to `target` and temporary files inside it
/// that belong to processes no longer running; says so on stderr.
pub fn remove_stale(target: &Path) {
    let (Some(parent), Some(base)) = (target.parent(), target.file_name()) else {
        return;
    };
    let prefix = format!(".{}.staging-", base.to_string_lossy());
    remove_dead(parent, &|name| name.starts_with(&prefix));
    remove_dead(target, &|name| !name.contains(".staging-"));
}

#[cfg(test)]
mod tests {
    use super::own_temporary;

    #[test]
    fn only_the_exact_patterns_are_stickleg_s_own() {
        for (name, pid) in [
            (".trace.csv.tmp-123", 123),
            (".fig2.tmp-77.png", 77),
            (".out.staging-9-0", 9),
            (".stickleg-write-test-5", 5),
        ] {
            assert_eq!(own_temporary(name), Some(pid), "{name}");
        }
        for name in [
            ".git",
            ".venv",
            ".gitignore",
            ".tmp-1",
            ".x.tmp-",
            ".x.tmp-12a",
            ".x.tmp-12.",
            ".x.staging-1",
            ".x.staging-1-a",
            ".staging-1-2",
            "trace.csv.tmp-1",
            ".stickleg-write-test-",
        ] {
            assert_eq!(own_temporary(name), None, "{name}");
        }
    }
}
