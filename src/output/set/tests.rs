use super::*;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stickleg-set-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_set(target: &Path, content: &str) {
    let s = Staging::begin(target, Place::of("run.json")).unwrap();
    std::fs::write(s.dir().join("a.csv"), content).unwrap();
    std::fs::create_dir(s.dir().join("sub")).unwrap();
    std::fs::write(s.dir().join("sub/b.csv"), content).unwrap();
    write_record(s.dir(), "run.json", serde_json::json!({"run": content})).unwrap();
    s.commit().unwrap();
}

#[test]
fn a_set_replaces_the_old_one_whole_and_keeps_foreign_files() {
    let d = scratch("swap");
    let target = d.join("out");
    write_set(&target, "one");
    std::fs::write(target.join("notes.txt"), "mine").unwrap();
    std::fs::write(target.join("trace.partial.csv"), "old partial").unwrap();
    // A user's hidden files and folders are theirs as much as notes.txt.
    std::fs::create_dir_all(target.join(".git/refs")).unwrap();
    std::fs::write(target.join(".git/HEAD"), "ref: refs/heads/main").unwrap();
    std::fs::create_dir_all(target.join(".venv/bin")).unwrap();
    std::fs::write(target.join(".gitignore"), "*.csv").unwrap();
    std::fs::write(target.join("draft.partial.txt"), "mine too").unwrap();
    write_set(&target, "two");
    for (rel, want) in [
        (".git/HEAD", "ref: refs/heads/main"),
        (".gitignore", "*.csv"),
        ("draft.partial.txt", "mine too"),
    ] {
        assert_eq!(
            std::fs::read_to_string(target.join(rel)).unwrap(),
            want,
            "{rel}"
        );
    }
    assert!(target.join(".git/refs").is_dir() && target.join(".venv/bin").is_dir());
    assert_eq!(
        std::fs::read_to_string(target.join("a.csv")).unwrap(),
        "two"
    );
    assert_eq!(
        std::fs::read_to_string(target.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!target.join("trace.partial.csv").exists());
    let files = verify(&target, "run.json").unwrap();
    assert_eq!(files.keys().collect::<Vec<_>>(), ["a.csv", "sub/b.csv"]);
    // Nothing staged is left beside it.
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn verify_finds_a_changed_a_missing_and_a_swapped_file() {
    let d = scratch("verify");
    let target = d.join("out");
    write_set(&target, "one");
    std::fs::write(target.join("a.csv"), "onf").unwrap();
    assert!(matches!(
        verify(&target, "run.json"),
        Err(SetError::Mismatch { .. })
    ));
    std::fs::write(target.join("a.csv"), "one!").unwrap();
    assert!(matches!(
        verify(&target, "run.json"),
        Err(SetError::Mismatch { .. })
    ));
    std::fs::remove_file(target.join("a.csv")).unwrap();
    assert!(matches!(
        verify(&target, "run.json"),
        Err(SetError::Missing { .. })
    ));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_uncommitted_set_leaves_the_old_one_and_keeps_partials_beside_it() {
    let d = scratch("fail");
    let target = d.join("out");
    write_set(&target, "one");
    {
        let s = Staging::begin(&target, Place::of("run.json")).unwrap();
        std::fs::write(s.dir().join("a.csv"), "half").unwrap();
    }
    verify(&target, "run.json").unwrap();
    let s = Staging::begin(&target, Place::of("run.json")).unwrap();
    std::fs::write(s.dir().join("a.csv"), "half").unwrap();
    std::fs::write(s.dir().join("a.partial.csv"), "half").unwrap();
    let kept = s.keep_partial();
    assert_eq!(kept, [target.join("a.partial.csv")]);
    verify(&target, "run.json").unwrap();
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn stale_staging_of_a_dead_process_is_removed() {
    let d = scratch("stale");
    let target = d.join("out");
    write_set(&target, "one");
    // pid 0 never names a user process (and /proc/0 does not exist).
    let stale = d.join(".out.staging-0-7");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(target.join(".trace.csv.tmp-0"), "x").unwrap();
    let live = d.join(format!(".out.staging-{}-99", std::process::id()));
    std::fs::create_dir(&live).unwrap();
    remove_stale(&target);
    assert!(!stale.exists());
    assert!(!target.join(".trace.csv.tmp-0").exists());
    assert!(live.exists(), "a running process's staging folder is left");
    std::fs::remove_dir_all(&d).unwrap();
}
