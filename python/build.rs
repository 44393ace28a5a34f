//! Puts the shipped model files inside the Python package, so that the wheel
//! carries them and `stickleg.models_dir()` names a folder that exists after
//! `pip install`. The files are copied from the repository's models/ (the one
//! place they are written); the extension also compiles their texts in, and a
//! Python test checks that the two are the same bytes.

use std::fs;
use std::path::Path;

fn main() {
    let source = Path::new("../models");
    let target = Path::new("stickleg/models");
    println!("cargo:rerun-if-changed=../models");
    fs::create_dir_all(target).expect("create python/stickleg/models");
    let mut names: Vec<_> = fs::read_dir(source)
        .expect("read ../models")
        .map(|entry| entry.expect("list ../models").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "json"))
        .collect();
    names.sort();
    for path in names {
        let text = fs::read(&path).expect("read a model file");
        let copy = target.join(path.file_name().expect("a file name"));
        // Written only when it differs, so a rebuild leaves the file alone.
        if fs::read(&copy).ok().as_deref() != Some(text.as_slice()) {
            fs::write(&copy, &text).expect("write python/stickleg/models");
        }
    }
}
