//! The arithmetic of the wrapper's `N_Vector`s, in Rust.
//!
//! The storage stays SUNDIALS' serial layout (`N_VNew_Serial`): the dense and
//! KLU linear solvers take only vectors whose ID says serial, and read the
//! array directly. What [`install`] changes is the operation table: every
//! arithmetic and reduction operation, and every fused and array operation,
//! becomes one of the functions below. CVODE and ARKODE clone their work
//! vectors from the state vector, and a clone copies the table, so one call
//! on the state vector covers an integrator's every vector.
//!
//! Each function computes what SUNDIALS 6.4.1's serial vector computes with
//! its fused operations on (`nvector_serial.c`), in the same order of floating
//! point operations, so the results are the same bits; the tests compare
//! every operation with the C original, special cases and aliasing included.
//! The serial code has separate loops for coefficients of ±1, for `a == b`
//! and for writing in place; where such a loop gives the same bits as the
//! general formula (a product by ±1 is exact, and `y - x` is `y + (-x)` in
//! IEEE 754), one loop does both here. `a == b` and `a == -b` round
//! differently (`a * (x + y)`) and keep their own loops.
//!
//! The gain is in the calls, not the arithmetic: for vectors of 2 to 28
//! components a SUNDIALS vector operation is mostly the hop through the
//! shared library's stubs, and a fused operation here is one call whose loops
//! the compiler sees whole.

use std::cell::Cell;
use std::os::raw::c_int;

use sundials_sys as sys;

mod fused;
#[cfg(test)]
mod tests;

type V = sys::N_Vector;

/// Points the operation table of the serial vector `v` at the functions of
/// this module.
///
/// # Safety
/// `v` must be a live vector made by `N_VNew_Serial`.
pub(super) unsafe fn install(v: V) {
    // SAFETY: a live vector's operation table, which only it uses (clones
    // copy it).
    let ops = unsafe { &mut *(*v).ops };
    ops.nvlinearsum = Some(linear_sum);
    ops.nvconst = Some(constant);
    ops.nvprod = Some(prod);
    ops.nvdiv = Some(div);
    ops.nvscale = Some(scale);
    ops.nvabs = Some(abs);
    ops.nvinv = Some(inv);
    ops.nvaddconst = Some(add_const);
    ops.nvdotprod = Some(dot);
    ops.nvmaxnorm = Some(max_norm);
    ops.nvwrmsnorm = Some(wrms_norm);
    ops.nvwrmsnormmask = Some(wrms_norm_mask);
    ops.nvmin = Some(min);
    ops.nvwl2norm = Some(wl2_norm);
    ops.nvl1norm = Some(l1_norm);
    ops.nvcompare = Some(compare);
    ops.nvinvtest = Some(inv_test);
    ops.nvconstrmask = Some(constr_mask);
    ops.nvminquotient = Some(min_quotient);
    ops.nvwsqrsumlocal = Some(wsqr_sum);
    ops.nvwsqrsummasklocal = Some(wsqr_sum_mask);
    ops.nvlinearcombination = Some(fused::linear_combination);
    ops.nvscaleaddmulti = Some(fused::scale_add_multi);
    ops.nvdotprodmulti = Some(fused::dot_multi);
    ops.nvlinearsumvectorarray = Some(fused::linear_sum_array);
    ops.nvscalevectorarray = Some(fused::scale_array);
    ops.nvconstvectorarray = Some(fused::const_array);
    ops.nvwrmsnormvectorarray = Some(fused::wrms_norm_array);
    ops.nvwrmsnormmaskvectorarray = Some(fused::wrms_norm_mask_array);
    ops.nvscaleaddmultivectorarray = Some(fused::scale_add_multi_array);
    ops.nvlinearcombinationvectorarray = Some(fused::linear_combination_array);
}

/// The components of `v` as cells. SUNDIALS passes one vector as both input
/// and output (`z == x`), which shared cells allow and `&mut [f64]` would not.
///
/// # Safety
/// `v` must be a live serial vector that outlives `'a`.
unsafe fn cells<'a>(v: V) -> &'a [Cell<f64>] {
    // SAFETY: a serial vector's content holds `length` contiguous reals, and
    // `Cell<f64>` has the layout of `f64`.
    unsafe {
        let content = &*((*v).content as *const sys::_N_VectorContent_Serial);
        std::slice::from_raw_parts(content.data as *const Cell<f64>, content.length as usize)
    }
}

/// The vectors of an array argument.
///
/// # Safety
/// `array` must point to `n` live vectors that outlive `'a`.
unsafe fn vectors<'a>(array: *mut V, n: c_int) -> &'a [V] {
    // SAFETY: as the caller promises.
    unsafe { std::slice::from_raw_parts(array, n as usize) }
}

/// The `n` reals an array argument points to.
///
/// # Safety
/// `values` must point to `n` reals that outlive `'a`.
unsafe fn reals<'a>(values: *mut f64, n: c_int) -> &'a [Cell<f64>] {
    // SAFETY: as the caller promises.
    unsafe { std::slice::from_raw_parts(values as *const Cell<f64>, n as usize) }
}

/// z[i] = f(x[i], y[i]), element by element, so `z` may be `x` or `y`.
#[inline(always)]
fn zip(x: &[Cell<f64>], y: &[Cell<f64>], z: &[Cell<f64>], f: impl Fn(f64, f64) -> f64) {
    for ((x, y), z) in x.iter().zip(y).zip(z) {
        z.set(f(x.get(), y.get()));
    }
}

/// z[i] = f(x[i]).
#[inline(always)]
fn map(x: &[Cell<f64>], z: &[Cell<f64>], f: impl Fn(f64) -> f64) {
    for (x, z) in x.iter().zip(z) {
        z.set(f(x.get()));
    }
}

/// The fold of f over the pairs (x[i], y[i]), from `init`, in index order.
#[inline(always)]
fn fold(x: &[Cell<f64>], y: &[Cell<f64>], init: f64, f: impl Fn(f64, f64, f64) -> f64) -> f64 {
    x.iter()
        .zip(y)
        .fold(init, |acc, (x, y)| f(acc, x.get(), y.get()))
}

/// SUNDIALS' `SUNRsqrt`: 0 for a sum that is not positive.
fn root(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else {
        x.sqrt()
    }
}

fn unit(a: f64) -> bool {
    a == 1.0 || a == -1.0
}

fn lin(a: f64, x: &[Cell<f64>], b: f64, y: &[Cell<f64>], z: &[Cell<f64>]) {
    // The serial vector tests ±1 first; only then a == b and a == -b.
    if a == b && !unit(a) {
        zip(x, y, z, |x, y| a * (x + y));
    } else if a == -b && !unit(a) {
        zip(x, y, z, |x, y| a * (x - y));
    } else {
        zip(x, y, z, |x, y| a * x + b * y);
    }
}

fn sqr_sum(x: &[Cell<f64>], w: &[Cell<f64>]) -> f64 {
    fold(x, w, 0.0, |s, x, w| {
        let p = x * w;
        s + p * p
    })
}

fn sqr_sum_mask(x: &[Cell<f64>], w: &[Cell<f64>], id: &[Cell<f64>]) -> f64 {
    let mut s = 0.0;
    for ((x, w), id) in x.iter().zip(w).zip(id) {
        if id.get() > 0.0 {
            let p = x.get() * w.get();
            s += p * p;
        }
    }
    s
}

fn wrms(x: &[Cell<f64>], w: &[Cell<f64>]) -> f64 {
    root(sqr_sum(x, w) / x.len() as f64)
}

fn wrms_mask(x: &[Cell<f64>], w: &[Cell<f64>], id: &[Cell<f64>]) -> f64 {
    root(sqr_sum_mask(x, w, id) / x.len() as f64)
}

// The operations. SAFETY, for every `unsafe` block below: SUNDIALS calls an
// operation with live serial vectors of one length, and with arrays of
// `nvec` (and `nsum`) of them and of their coefficients.

unsafe extern "C" fn linear_sum(a: f64, x: V, b: f64, y: V, z: V) {
    let (x, y, z) = unsafe { (cells(x), cells(y), cells(z)) };
    lin(a, x, b, y, z);
}

unsafe extern "C" fn constant(c: f64, z: V) {
    let z = unsafe { cells(z) };
    z.iter().for_each(|z| z.set(c));
}

unsafe extern "C" fn prod(x: V, y: V, z: V) {
    let (x, y, z) = unsafe { (cells(x), cells(y), cells(z)) };
    zip(x, y, z, |x, y| x * y);
}

unsafe extern "C" fn div(x: V, y: V, z: V) {
    let (x, y, z) = unsafe { (cells(x), cells(y), cells(z)) };
    zip(x, y, z, |x, y| x / y);
}

unsafe extern "C" fn scale(c: f64, x: V, z: V) {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    map(x, z, |x| c * x);
}

unsafe extern "C" fn abs(x: V, z: V) {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    map(x, z, f64::abs);
}

unsafe extern "C" fn inv(x: V, z: V) {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    map(x, z, |x| 1.0 / x);
}

unsafe extern "C" fn add_const(x: V, b: f64, z: V) {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    map(x, z, |x| x + b);
}

unsafe extern "C" fn dot(x: V, y: V) -> f64 {
    let (x, y) = unsafe { (cells(x), cells(y)) };
    fold(x, y, 0.0, |s, x, y| s + x * y)
}

unsafe extern "C" fn max_norm(x: V) -> f64 {
    let x = unsafe { cells(x) };
    fold(x, x, 0.0, |m, x, _| if x.abs() > m { x.abs() } else { m })
}

unsafe extern "C" fn wsqr_sum(x: V, w: V) -> f64 {
    let (x, w) = unsafe { (cells(x), cells(w)) };
    sqr_sum(x, w)
}

unsafe extern "C" fn wsqr_sum_mask(x: V, w: V, id: V) -> f64 {
    let (x, w, id) = unsafe { (cells(x), cells(w), cells(id)) };
    sqr_sum_mask(x, w, id)
}

unsafe extern "C" fn wrms_norm(x: V, w: V) -> f64 {
    let (x, w) = unsafe { (cells(x), cells(w)) };
    wrms(x, w)
}

unsafe extern "C" fn wrms_norm_mask(x: V, w: V, id: V) -> f64 {
    let (x, w, id) = unsafe { (cells(x), cells(w), cells(id)) };
    wrms_mask(x, w, id)
}

unsafe extern "C" fn min(x: V) -> f64 {
    let x = unsafe { cells(x) };
    fold(x, x, x[0].get(), |m, x, _| if x < m { x } else { m })
}

unsafe extern "C" fn wl2_norm(x: V, w: V) -> f64 {
    let (x, w) = unsafe { (cells(x), cells(w)) };
    root(sqr_sum(x, w))
}

unsafe extern "C" fn l1_norm(x: V) -> f64 {
    let x = unsafe { cells(x) };
    fold(x, x, 0.0, |s, x, _| s + x.abs())
}

unsafe extern "C" fn compare(c: f64, x: V, z: V) {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    map(x, z, |x| if x.abs() >= c { 1.0 } else { 0.0 });
}

unsafe extern "C" fn inv_test(x: V, z: V) -> c_int {
    let (x, z) = unsafe { (cells(x), cells(z)) };
    let mut no_zero = 1;
    for (x, z) in x.iter().zip(z) {
        if x.get() == 0.0 {
            no_zero = 0;
        } else {
            z.set(1.0 / x.get());
        }
    }
    no_zero
}

unsafe extern "C" fn constr_mask(c: V, x: V, m: V) -> c_int {
    let (c, x, m) = unsafe { (cells(c), cells(x), cells(m)) };
    let mut violated = false;
    for ((c, x), m) in c.iter().zip(x).zip(m) {
        let (c, x) = (c.get(), x.get());
        let broken =
            c != 0.0 && ((c.abs() > 1.5 && x * c <= 0.0) || (c.abs() > 0.5 && x * c < 0.0));
        m.set(if broken { 1.0 } else { 0.0 });
        violated |= broken;
    }
    c_int::from(!violated)
}

unsafe extern "C" fn min_quotient(num: V, denom: V) -> f64 {
    let (num, denom) = unsafe { (cells(num), cells(denom)) };
    let mut min: Option<f64> = None;
    for (n, d) in num.iter().zip(denom).filter(|(_, d)| d.get() != 0.0) {
        let q = n.get() / d.get();
        // SUNMIN(min, q), NaN included.
        min = Some(min.map_or(q, |m| if m < q { m } else { q }));
    }
    min.unwrap_or(f64::MAX)
}
