//! Leftovers of processes that died mid-write: staging folders and temporary files, recognised by the pid in their name.

use super::Path;

pub(super) fn pid_running(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

/// The pid in a name `….staging-<pid>-<n>` or `.<file>.tmp-<pid>`.
pub(super) fn pid_in(name: &str, marker: &str) -> Option<u32> {
    let rest = &name[name.rfind(marker)? + marker.len()..];
    rest.split('-').next()?.parse().ok()
}

/// Removes staging folders next to `target` and temporary files inside it
/// that belong to processes no longer running; says so on stderr.
pub fn remove_stale(target: &Path) {
    let (Some(parent), Some(base)) = (target.parent(), target.file_name()) else {
        return;
    };
    let prefix = format!(".{}.staging-", base.to_string_lossy());
    if let Ok(entries) = std::fs::read_dir(parent) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with(&prefix) {
                continue;
            }
            if let Some(pid) = pid_in(&name, ".staging-").filter(|&p| !pid_running(p)) {
                if std::fs::remove_dir_all(e.path()).is_ok() {
                    eprintln!(
                        "note: removed {}, left by process {pid} (no longer running)",
                        e.path().display()
                    );
                }
            }
        }
    }
    if let Ok(entries) = std::fs::read_dir(target) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let pid = if name.starts_with('.') {
                pid_in(&name, ".tmp-").or_else(|| pid_in(&name, "write-test-"))
            } else {
                None
            };
            if let Some(pid) = pid.filter(|&p| !pid_running(p)) {
                if std::fs::remove_file(e.path()).is_ok() {
                    eprintln!(
                        "note: removed {}, left by process {pid} (no longer running)",
                        e.path().display()
                    );
                }
            }
        }
    }
}
