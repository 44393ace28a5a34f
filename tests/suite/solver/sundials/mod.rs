//! SUNDIALS 6.4.1's own examples, written again against the public
//! `stickleg::cvode` wrapper only, each printing what the C program prints.
//!
//! Each test compares its text with two others, line by line and exactly
//! (every printed value to its printed digits, every counter):
//! - the output SUNDIALS publishes beside the example, which Debian's
//!   libsundials-dev installs under [`EXAMPLES`];
//! - the C example itself, compiled here with `cc` (the C compiler the
//!   Rust toolchain links with) against the same Debian libraries, and run.
//!
//! The second shows that the wrapper drives the library exactly as the C
//! program does on this machine; the first, that the library is the one
//! SUNDIALS tested. Where the published file differs from the C program
//! run here, the test names the lines and the reason.

mod ark_analytic_nonlin;
mod cv_adv_diff_bnd;
mod cv_direct_demo_ls;
mod cv_disc_dns;
mod cv_roberts;

use std::path::{Path, PathBuf};
use std::process::Command;

/// Where Debian's libsundials-dev installs SUNDIALS' examples.
pub const EXAMPLES: &str = "/usr/share/doc/libsundials-dev/examples";

/// C's `%.{prec}e`: mantissa, `e`, sign, at least two exponent digits.
pub fn e(x: f64, prec: usize) -> String {
    let s = format!("{x:.prec$e}");
    let (mantissa, exp) = s.split_once('e').expect("Rust's {:e} has an exponent");
    let exp: i32 = exp.parse().expect("an integer exponent");
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{mantissa}e{sign}{:02}", exp.abs())
}

/// C's `%.{prec}g`: the shorter of `%e` and `%f` at `prec` significant
/// digits, trailing zeros dropped.
pub fn g(x: f64, prec: usize) -> String {
    let p = prec.max(1);
    if x == 0.0 {
        return "0".into();
    }
    let exp: i32 = e(x, p - 1)
        .split_once('e')
        .map(|(_, x)| x.parse().expect("an exponent"))
        .expect("an exponent");
    let trim = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if exp < -4 || exp >= p as i32 {
        let s = e(x, p - 1);
        let (m, x) = s.split_once('e').expect("an exponent");
        format!("{}e{x}", trim(m.to_string()))
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        trim(format!("{x:.decimals$}"))
    }
}

/// The published output of example `name` (e.g. "cvode/serial/cvDisc_dns").
pub fn published(name: &str) -> String {
    let path = Path::new(EXAMPLES).join(format!("{name}.out"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read {} ({e}): the README's test command installs libsundials-dev, which holds it",
            path.display()
        )
    })
}

/// The output of the C example `name`, compiled against Debian's SUNDIALS
/// and run in a folder of its own.
pub fn c_program(name: &str) -> String {
    let source = Path::new(EXAMPLES).join(format!("{name}.c"));
    let stem = source.file_stem().unwrap().to_string_lossy().into_owned();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("sundials-c-{stem}"));
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join(&stem);
    let libs = [
        "sundials_cvode",
        "sundials_arkode",
        "sundials_nvecserial",
        "sundials_sunmatrixdense",
        "sundials_sunmatrixband",
        "sundials_sunmatrixsparse",
        "sundials_sunlinsoldense",
        "sundials_sunlinsolband",
        "sundials_sunlinsolklu",
        "klu",
        "m",
    ];
    let built = Command::new("cc")
        .args(["-O2", "-I/usr/include/suitesparse", "-o"])
        .arg(&exe)
        .arg(&source)
        .args(libs.iter().map(|l| format!("-l{l}")))
        .output()
        .expect("cc runs (the Rust toolchain links with it)");
    assert!(
        built.status.success(),
        "cc {}: {}",
        source.display(),
        String::from_utf8_lossy(&built.stderr)
    );
    let run = Command::new(&exe).current_dir(&dir).output().unwrap();
    assert!(run.status.success(), "{} failed", exe.display());
    String::from_utf8(run.stdout).unwrap()
}

/// Asserts that `ours` and `theirs` are the same text, naming the first
/// line that differs, except the lines (1-based) in `except`.
pub fn same_lines(ours: &str, theirs: &str, against: &str, except: &[usize]) {
    let a: Vec<&str> = ours.lines().collect();
    let b: Vec<&str> = theirs.lines().collect();
    assert_eq!(
        a.len(),
        b.len(),
        "{against}: {} lines here, {} there\n--- here:\n{ours}",
        a.len(),
        b.len()
    );
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        if !except.contains(&(i + 1)) {
            assert_eq!(x, y, "{against}, line {}", i + 1);
        }
    }
}

/// Checks the wrapper's text of example `name` against its published
/// output (but for the lines in `unpublished`) and against the C program.
pub fn check(name: &str, ours: &str, unpublished: &[usize]) {
    same_lines(
        ours,
        &c_program(name),
        &format!("{name} as compiled here"),
        &[],
    );
    same_lines(ours, &published(name), &format!("{name}.out"), unpublished);
}

#[test]
fn the_printf_forms_match_c() {
    assert_eq!(e(0.26391, 4), "2.6391e-01");
    assert_eq!(e(4.0e10, 4), "4.0000e+10");
    assert_eq!(e(-2.12391e-5, 5), "-2.12391e-05");
    assert_eq!(e(1e-100, 1), "1.0e-100");
    assert_eq!(g(0.0, 6), "0");
    assert_eq!(g(1e-5, 6), "1e-05");
    assert_eq!(g(1e-6, 2), "1e-06");
    assert_eq!(g(0.1, 6), "0.1");
    assert_eq!(g(10.12157090914652, 16), "10.12157090914652");
    assert_eq!(g(6.103515625000001e-12, 16), "6.103515625000001e-12");
    assert_eq!(g(123456.0, 3), "1.23e+05");
    assert_eq!(g(417.0, 16), "417");
}
