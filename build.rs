//! Build-time checks for the system SUNDIALS that `sundials-sys` links.
//!
//! stickleg is meant to run on Debian's SUNDIALS 6.4.1 (the `libsundials-dev`
//! package). `sundials-sys` silently builds a vendored SUNDIALS 7 when it cannot
//! find system headers; this script refuses to go on in that case, with the
//! command that fixes it, and passes the header's version string to the crate as
//! `STICKLEG_SUNDIALS_HEADER_VERSION`.
//!
//! `sundials-sys` binds CVODE, the sparse matrix and both nonlinear solvers,
//! but not the KLU linear solver (its `klu` feature would pull in a separate
//! SuiteSparse crate). stickleg binds the one KLU constructor it needs from
//! Debian's own header here, with bindgen, and links Debian's
//! `libsundials_sunlinsolklu` and `libklu` (both come with `libsundials-dev`).
//!
//! The figures of `stickleg replicate` need one TrueType font, embedded in the
//! binary so that it draws the same text everywhere: Debian's DejaVu Sans
//! (package `fonts-dejavu-core`), or the file named by `STICKLEG_FONT`.

use std::path::PathBuf;

const FIX: &str =
    "apt-get install -y libsundials-dev libsuitesparse-dev libclang-dev fonts-dejavu-core";

/// Where Debian puts SuiteSparse's headers (klu.h, included by sunlinsol_klu.h).
const SUITESPARSE_INCLUDE: &str = "/usr/include/suitesparse";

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

    bind_klu(&include);
    bind_erkstep(&include);
    bind_cvdiag(&include);
    link_static();

    println!("cargo:rerun-if-env-changed=STICKLEG_FONT");
    let font = std::env::var("STICKLEG_FONT").unwrap_or_else(|_| DEFAULT_FONT.to_string());
    if !std::path::Path::new(&font).is_file() {
        fail(&format!("font {font} not found (the figures embed it). Install it with:\n\n    {FIX}\n\nor point STICKLEG_FONT at another .ttf file."));
    }
    println!("cargo:rerun-if-changed={font}");
    println!("cargo:rustc-env=STICKLEG_FONT_PATH={font}");
}

/// Generates `klu_bindings.rs` in OUT_DIR: the declaration of `SUNLinSol_KLU`
/// from Debian's header, using sundials-sys's own handle types so that the
/// two sets of bindings fit together.
fn bind_klu(include: &std::path::Path) {
    let header = include.join("sunlinsol").join("sunlinsol_klu.h");
    println!("cargo:rerun-if-changed={}", header.display());
    let suitesparse = std::env::var("SUITESPARSE_INCLUDE_DIR")
        .unwrap_or_else(|_| SUITESPARSE_INCLUDE.to_string());
    println!("cargo:rerun-if-env-changed=SUITESPARSE_INCLUDE_DIR");
    if !header.is_file() || !std::path::Path::new(&suitesparse).join("klu.h").is_file() {
        fail(&format!(
            "the KLU solver's headers ({} and {suitesparse}/klu.h) are missing; install them with:\n\n    {FIX}\n",
            header.display()
        ));
    }
    let bindings = bindgen::Builder::default()
        .header(header.display().to_string())
        .clang_arg(format!("-I{}", include.display()))
        .clang_arg(format!("-I{suitesparse}"))
        .allowlist_function("SUNLinSol_KLU")
        .allowlist_recursively(false)
        .raw_line("use sundials_sys::{N_Vector, SUNContext, SUNLinearSolver, SUNMatrix};")
        .generate()
        .unwrap_or_else(|e| fail(&format!("bindgen could not read {}: {e}", header.display())));
    write_bindings(&bindings, "klu_bindings.rs");
    println!("cargo:rustc-link-lib=dylib=sundials_sunlinsolklu");
    println!("cargo:rustc-link-lib=dylib=klu");
}

/// The ERKStep calls stickleg makes (ARKODE's explicit Runge–Kutta
/// stepper), which sundials-sys links with its `arkode` feature but does not
/// declare: generated into `erkstep_bindings.rs` from Debian's header.
const ERKSTEP_FUNCTIONS: [&str; 30] = [
    "ERKStepCreate",
    "ERKStepFree",
    "ERKStepReset",
    "ERKStepSStolerances",
    "ERKStepSVtolerances",
    "ERKStepSetUserData",
    "ERKStepSetErrHandlerFn",
    "ERKStepSetOrder",
    "ERKStepSetMaxNumSteps",
    "ERKStepSetMaxStep",
    "ERKStepSetInitStep",
    "ERKStepSetStopTime",
    "ERKStepRootInit",
    "ERKStepSetRootDirection",
    "ERKStepSetNoInactiveRootWarn",
    "ERKStepEvolve",
    "ERKStepGetDky",
    "ERKStepGetRootInfo",
    "ERKStepGetCurrentTime",
    "ERKStepGetNumStepAttempts",
    "ERKStepGetTimestepperStats",
    "ERKStepGetNumGEvals",
    "ERKStepGetNumSteps",
    "ERKStepGetNumExpSteps",
    "ERKStepGetNumAccSteps",
    "ERKStepGetNumConstrFails",
    "ERKStepGetActualInitStep",
    "ERKStepGetLastStep",
    "ERKStepGetCurrentStep",
    "ERKStepGetWorkSpace",
];

fn bind_erkstep(include: &std::path::Path) {
    let header = include.join("arkode").join("arkode_erkstep.h");
    println!("cargo:rerun-if-changed={}", header.display());
    if !header.is_file() {
        fail(&format!(
            "ARKODE's header {} is missing; install it with:\n\n    {FIX}\n",
            header.display()
        ));
    }
    let mut builder = bindgen::Builder::default()
        .header(header.display().to_string())
        .clang_arg(format!("-I{}", include.display()))
        .allowlist_type("ARKRhsFn|ARKRootFn|ARKErrHandlerFn")
        .allowlist_var("ARK_(NORMAL|ONE_STEP|SUCCESS|TSTOP_RETURN|ROOT_RETURN|WARNING)")
        .allowlist_recursively(false)
        .raw_line("use sundials_sys::{N_Vector, SUNContext, realtype};");
    for f in ERKSTEP_FUNCTIONS {
        builder = builder.allowlist_function(f);
    }
    let bindings = builder
        .generate()
        .unwrap_or_else(|e| fail(&format!("bindgen could not read {}: {e}", header.display())));
    write_bindings(&bindings, "erkstep_bindings.rs");
}

/// Generates `cvdiag_bindings.rs` in OUT_DIR: CVODE's diagonal linear
/// solver (CVDiag), which sundials-sys links with its `cvode` feature but
/// does not declare.
fn bind_cvdiag(include: &std::path::Path) {
    let header = include.join("cvode").join("cvode_diag.h");
    println!("cargo:rerun-if-changed={}", header.display());
    if !header.is_file() {
        fail(&format!(
            "CVODE's header {} is missing; install it with:\n\n    {FIX}\n",
            header.display()
        ));
    }
    let bindings = bindgen::Builder::default()
        .header(header.display().to_string())
        .clang_arg(format!("-I{}", include.display()))
        .allowlist_function("CVDiag|CVDiagGetNumRhsEvals|CVDiagGetWorkSpace")
        .allowlist_recursively(false)
        .generate()
        .unwrap_or_else(|e| fail(&format!("bindgen could not read {}: {e}", header.display())));
    write_bindings(&bindings, "cvdiag_bindings.rs");
}

/// The static archives a binary needs, in an order in which each one's
/// references are defined by those after it: the solvers, the linear
/// and nonlinear solvers, the matrices, the vector, then KLU and its
/// orderings. (Every library sundials-sys names must be here, or the
/// linker falls back to its shared object.)
const STATIC_ARCHIVES: [&str; 21] = [
    "sundials_cvode",
    "sundials_arkode",
    "sundials_sunnonlinsolnewton",
    "sundials_sunnonlinsolfixedpoint",
    "sundials_sunlinsolklu",
    "sundials_sunlinsolband",
    "sundials_sunlinsoldense",
    "sundials_sunlinsolpcg",
    "sundials_sunlinsolspbcgs",
    "sundials_sunlinsolspfgmr",
    "sundials_sunlinsolspgmr",
    "sundials_sunlinsolsptfqmr",
    "sundials_sunmatrixband",
    "sundials_sunmatrixdense",
    "sundials_sunmatrixsparse",
    "sundials_nvecserial",
    "klu",
    "amd",
    "colamd",
    "btf",
    "suitesparseconfig",
];

/// With `STICKLEG_STATIC=1`, the crate's binaries link SUNDIALS and KLU
/// from Debian's static archives (in libsundials-dev and
/// libsuitesparse-dev), so that they run where neither is installed (the
/// stand-alone CLI archive). A folder of links to the archives alone goes
/// first on the search path, where the linker finds `-lsundials_cvode` as
/// an archive; the archives are then named once more, after everything
/// else, in [`STATIC_ARCHIVES`]' order, because an archive only supplies
/// what is undefined when the linker reaches it. Off, everything links as
/// shared objects (the tests, and the Python extension, which auditwheel
/// packs with its libraries).
fn link_static() {
    println!("cargo:rerun-if-env-changed=STICKLEG_STATIC");
    println!("cargo:rerun-if-env-changed=STICKLEG_STATIC_LIB_DIR");
    if std::env::var("STICKLEG_STATIC").as_deref() != Ok("1") {
        return;
    }
    let lib = std::env::var("STICKLEG_STATIC_LIB_DIR").map(PathBuf::from).unwrap_or_else(|_| {
        ["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib"]
            .into_iter()
            .map(PathBuf::from)
            .find(|d| d.join("libsundials_cvode.a").is_file())
            .unwrap_or_else(|| {
                fail(&format!(
                    "STICKLEG_STATIC=1 needs SUNDIALS' static archives (libsundials_cvode.a); \
                     install them with:\n\n    {FIX}\n(or name their folder in STICKLEG_STATIC_LIB_DIR)"
                ))
            })
    });
    let dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("static");
    std::fs::create_dir_all(&dir)
        .unwrap_or_else(|e| fail(&format!("cannot create {}: {e}", dir.display())));
    for name in STATIC_ARCHIVES {
        let archive = lib.join(format!("lib{name}.a"));
        if !archive.is_file() {
            fail(&format!(
                "{} is missing; install it with:\n\n    {FIX}\n",
                archive.display()
            ));
        }
        let link = dir.join(format!("lib{name}.a"));
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&archive, &link)
            .unwrap_or_else(|e| fail(&format!("cannot link {}: {e}", link.display())));
        println!("cargo:rerun-if-changed={}", archive.display());
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in STATIC_ARCHIVES {
        println!(
            "cargo:rustc-link-arg={}",
            dir.join(format!("lib{name}.a")).display()
        );
    }
}

/// Writes generated bindings to OUT_DIR/`file`, where the crate includes them.
fn write_bindings(bindings: &bindgen::Bindings, file: &str) {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join(file);
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", out.display())));
}

fn fail(message: &str) -> ! {
    eprintln!("\nerror: {message}");
    // cargo shows build-script stderr only on failure; put the fix in the
    // one-line warning too, where it is seen first.
    println!("cargo:warning=system packages are missing or of another version; run: {FIX}");
    std::process::exit(1);
}
