//! The fused and array operations: one call for a linear combination of
//! several vectors, or for the same operation on several vectors.

use std::cell::Cell;
use std::os::raw::c_int;

use super::{cells, fold, lin, map, reals, vectors, wrms, wrms_mask, zip, V};

/// z = sum of c[i] * x(i): one term a scaling, two a linear sum, more
/// c[0] * x(0) and then each term in turn. (For x(0) == z and c[0] == 1 the
/// serial vector skips that product, which is exact.)
fn combination<'a>(c: &[Cell<f64>], x: impl Fn(usize) -> &'a [Cell<f64>], z: &[Cell<f64>]) {
    match c.len() {
        1 => map(x(0), z, |x| c[0].get() * x),
        2 => lin(c[0].get(), x(0), c[1].get(), x(1), z),
        _ => {
            let c0 = c[0].get();
            map(x(0), z, |x| c0 * x);
            for (i, ci) in c.iter().enumerate().skip(1) {
                let ci = ci.get();
                zip(x(i), z, z, |x, z| z + ci * x);
            }
        }
    }
}

// SAFETY, for every `unsafe` block below: as in the parent module.

pub(super) unsafe extern "C" fn linear_combination(
    nvec: c_int,
    c: *mut f64,
    x: *mut V,
    z: V,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (c, x, z) = unsafe { (reals(c, nvec), vectors(x, nvec), cells(z)) };
    combination(c, |i| unsafe { cells(x[i]) }, z);
    0
}

pub(super) unsafe extern "C" fn scale_add_multi(
    nvec: c_int,
    a: *mut f64,
    x: V,
    y: *mut V,
    z: *mut V,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (a, x, y, z) = unsafe { (reals(a, nvec), cells(x), vectors(y, nvec), vectors(z, nvec)) };
    for ((a, &y), &z) in a.iter().zip(y).zip(z) {
        let (a, y, z) = (a.get(), unsafe { cells(y) }, unsafe { cells(z) });
        zip(x, y, z, |x, y| a * x + y);
    }
    0
}

pub(super) unsafe extern "C" fn dot_multi(nvec: c_int, x: V, y: *mut V, dots: *mut f64) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (x, y, dots) = unsafe { (cells(x), vectors(y, nvec), reals(dots, nvec)) };
    for (&y, d) in y.iter().zip(dots) {
        let y = unsafe { cells(y) };
        d.set(fold(x, y, 0.0, |s, x, y| s + x * y));
    }
    0
}

pub(super) unsafe extern "C" fn linear_sum_array(
    nvec: c_int,
    a: f64,
    x: *mut V,
    b: f64,
    y: *mut V,
    z: *mut V,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (x, y, z) = unsafe { (vectors(x, nvec), vectors(y, nvec), vectors(z, nvec)) };
    for ((&x, &y), &z) in x.iter().zip(y).zip(z) {
        let (x, y, z) = unsafe { (cells(x), cells(y), cells(z)) };
        lin(a, x, b, y, z);
    }
    0
}

pub(super) unsafe extern "C" fn scale_array(
    nvec: c_int,
    c: *mut f64,
    x: *mut V,
    z: *mut V,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (c, x, z) = unsafe { (reals(c, nvec), vectors(x, nvec), vectors(z, nvec)) };
    for ((c, &x), &z) in c.iter().zip(x).zip(z) {
        let (c, x, z) = (c.get(), unsafe { cells(x) }, unsafe { cells(z) });
        map(x, z, |x| c * x);
    }
    0
}

pub(super) unsafe extern "C" fn const_array(nvec: c_int, c: f64, z: *mut V) -> c_int {
    if nvec < 1 {
        return -1;
    }
    for &z in unsafe { vectors(z, nvec) } {
        unsafe { cells(z) }.iter().for_each(|z| z.set(c));
    }
    0
}

pub(super) unsafe extern "C" fn wrms_norm_array(
    nvec: c_int,
    x: *mut V,
    w: *mut V,
    norms: *mut f64,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (x, w, norms) = unsafe { (vectors(x, nvec), vectors(w, nvec), reals(norms, nvec)) };
    for ((&x, &w), norm) in x.iter().zip(w).zip(norms) {
        norm.set(wrms(unsafe { cells(x) }, unsafe { cells(w) }));
    }
    0
}

pub(super) unsafe extern "C" fn wrms_norm_mask_array(
    nvec: c_int,
    x: *mut V,
    w: *mut V,
    id: V,
    norms: *mut f64,
) -> c_int {
    if nvec < 1 {
        return -1;
    }
    let (x, w, id) = unsafe { (vectors(x, nvec), vectors(w, nvec), cells(id)) };
    let norms = unsafe { reals(norms, nvec) };
    for ((&x, &w), norm) in x.iter().zip(w).zip(norms) {
        norm.set(wrms_mask(unsafe { cells(x) }, unsafe { cells(w) }, id));
    }
    0
}

/// Z[j][i] = a[j] * X[i] + Y[j][i], in the serial vector's order (i outer).
pub(super) unsafe extern "C" fn scale_add_multi_array(
    nvec: c_int,
    nsum: c_int,
    a: *mut f64,
    x: *mut V,
    y: *mut *mut V,
    z: *mut *mut V,
) -> c_int {
    if nvec < 1 || nsum < 1 {
        return -1;
    }
    let (a, x) = unsafe { (reals(a, nsum), vectors(x, nvec)) };
    let (y, z) = unsafe {
        (
            std::slice::from_raw_parts(y, nsum as usize),
            std::slice::from_raw_parts(z, nsum as usize),
        )
    };
    for (i, &x) in x.iter().enumerate() {
        let x = unsafe { cells(x) };
        for ((a, &y), &z) in a.iter().zip(y).zip(z) {
            let a = a.get();
            let (y, z) = unsafe { (cells(*y.add(i)), cells(*z.add(i))) };
            zip(x, y, z, |x, y| a * x + y);
        }
    }
    0
}

/// Z[j] = sum over i of c[i] * X[i][j], each as [`combination`].
pub(super) unsafe extern "C" fn linear_combination_array(
    nvec: c_int,
    nsum: c_int,
    c: *mut f64,
    x: *mut *mut V,
    z: *mut V,
) -> c_int {
    if nvec < 1 || nsum < 1 {
        return -1;
    }
    let (c, z) = unsafe { (reals(c, nsum), vectors(z, nvec)) };
    let x = unsafe { std::slice::from_raw_parts(x, nsum as usize) };
    for (j, &zj) in z.iter().enumerate() {
        let zj = unsafe { cells(zj) };
        combination(c, |i| unsafe { cells(*x[i].add(j)) }, zj);
    }
    0
}
