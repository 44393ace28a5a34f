//! Puts the shipped model files inside the Python package, so that the wheel
//! carries them and `stickleg.models_dir()` names a folder that exists after
//! `pip install`. The files are copied from the repository's models/ (the one
//! place they are written); the extension also compiles their texts in, and a
//! Python test checks that the two are the same bytes.

use std::fs;
use std::path::Path;

fn main() {
    println!("cargo:rerun-if-changed=../models");
    copy_json(Path::new("../models"), Path::new("stickleg/models"));
    // The extensions (the three-joint leg), as models_dir()/extensions.
    copy_json(
        Path::new("../models/extensions"),
        Path::new("stickleg/models/extensions"),
    );
}

/// Copies every .json file of `source` into `target`.
fn copy_json(source: &Path, target: &Path) {
    println!("cargo:rerun-if-changed={}", source.display());
    fs::create_dir_all(target).expect("create the package's model folder");
    let mut names: Vec<_> = fs::read_dir(source)
        .expect("read the repository's models")
        .map(|entry| entry.expect("list the models").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "json"))
        .collect();
    names.sort();
    for path in names {
        let text = fs::read(&path).expect("read a model file");
        let copy = target.join(path.file_name().expect("a file name"));
        // Written only when it differs, so a rebuild leaves the file alone.
        if fs::read(&copy).ok().as_deref() != Some(text.as_slice()) {
            fs::write(&copy, &text).expect("write the package's model folder");
        }
    }
}
