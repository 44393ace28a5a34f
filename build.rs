//! Build-time checks for the system SUNDIALS that `sundials-sys` links.
//!
//! stickleg is meant to run on Debian's SUNDIALS 6.4.1 (the `libsundials-dev`
//! package). `sundials-sys` silently builds a vendored SUNDIALS 7 when it cannot
//! find system headers; this script refuses to go on in that case, with the
//! command that fixes it, and passes the header's version string to the crate as
//! `STICKLEG_SUNDIALS_HEADER_VERSION`.
//!
//! The figures of `stickleg replicate` need one TrueType font, embedded in the
//! binary so that it draws the same text everywhere: Debian's DejaVu Sans
//! (package `fonts-dejavu-core`), or the file named by `STICKLEG_FONT`.

use std::path::PathBuf;

const FIX: &str = "apt-get install -y libsundials-dev libclang-dev fonts-dejavu-core";

/// Debian's DejaVu Sans, from `fonts-dejavu-core`.
const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

fn main() {
    println!("cargo:rerun-if-env-changed=SUNDIALS_INCLUDE_DIR");
    let include = std::env::var("SUNDIALS_INCLUDE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from("/usr/include"));
    let config = include.join("sundials").join("sundials_config.h");
    let cvode = include.join("cvode").join("cvode.h");
    println!("cargo:rerun-if-changed={}", config.display());

    for header in [&config, &cvode] {
        if !header.is_file() {
            fail(&format!(
                "SUNDIALS header {} not found. stickleg needs Debian's SUNDIALS 6 \
                 development files; install them with:\n\n    {FIX}\n",
                header.display()
            ));
        }
    }

    let text = std::fs::read_to_string(&config)
        .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", config.display())));
    let version = text
        .lines()
        .find_map(|line| {
            let rest = line.trim().strip_prefix("#define SUNDIALS_VERSION ")?;
            Some(rest.trim().trim_matches('"').to_string())
        })
        .unwrap_or_else(|| {
            fail(&format!(
                "{} has no SUNDIALS_VERSION line; is it a SUNDIALS 6 header? Reinstall with:\n\n    {FIX}\n",
                config.display()
            ))
        });
    if !version.starts_with("6.") {
        fail(&format!(
            "stickleg targets SUNDIALS 6.x (Debian 12 ships 6.4.1); the headers in {} are version {version}.\n\
             Install the Debian package with:\n\n    {FIX}\n",
            include.display()
        ));
    }
    println!("cargo:rustc-env=STICKLEG_SUNDIALS_HEADER_VERSION={version}");

    println!("cargo:rerun-if-env-changed=STICKLEG_FONT");
    let font = std::env::var("STICKLEG_FONT").unwrap_or_else(|_| DEFAULT_FONT.to_string());
    if !std::path::Path::new(&font).is_file() {
        fail(&format!("font {font} not found (the figures embed it). Install it with:\n\n    {FIX}\n\nor point STICKLEG_FONT at another .ttf file."));
    }
    println!("cargo:rerun-if-changed={font}");
    println!("cargo:rustc-env=STICKLEG_FONT_PATH={font}");
}

fn fail(message: &str) -> ! {
    eprintln!("\nerror: {message}");
    // cargo shows build-script stderr only on failure; put the fix in the
    // one-line warning too, where it is seen first.
    println!("cargo:warning=system packages are missing or of another version; run: {FIX}");
    std::process::exit(1);
}
