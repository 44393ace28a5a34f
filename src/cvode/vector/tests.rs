//! Each operation of the Rust table against SUNDIALS' serial original (fused
//! operations on, as CVODE runs it), bit for bit: the same call through the
//! generic `N_V...` dispatch on two sets of vectors with the same values, one
//! with the C table and one with [`install`]'s.

use std::os::raw::c_int;
use std::ptr;

use sundials_sys as sys;

use super::{install, V};

const LEN: usize = 7;
const COUNT: usize = 8;

/// Values with what the special cases turn on: zeros, signs, equal entries
/// in two vectors (so x - y is 0), wide magnitudes. Vector 7 holds
/// constraint codes.
fn values(k: usize) -> [f64; LEN] {
    if k == 7 {
        return [0.0, 1.0, -1.0, 2.0, -2.0, 1.0, 2.0];
    }
    let mut state = 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(k as u64 + 1);
    std::array::from_fn(|i| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        match (i, k % 3) {
            (3, _) => 0.1,               // the same in every vector
            (5, 0) => 0.0,               // a zero, for InvTest and MinQuotient
            (6, _) => unit * 1e-9,       // small
            (1, 1) => -unit.abs() * 1e6, // large, negative
            _ => unit * 3.0,
        }
    })
}

struct Set {
    ctx: sys::SUNContext,
    v: Vec<V>,
}

impl Set {
    fn new(rust: bool) -> Self {
        let mut ctx: sys::SUNContext = ptr::null_mut();
        // SAFETY: plain constructors; the set frees what it makes.
        unsafe {
            assert_eq!(sys::SUNContext_Create(ptr::null_mut(), &mut ctx), 0);
            let v = (0..COUNT)
                .map(|k| {
                    let v = sys::N_VNew_Serial(LEN as sys::sunindextype, ctx);
                    assert!(!v.is_null());
                    if rust {
                        install(v);
                    } else {
                        assert_eq!(sys::N_VEnableFusedOps_Serial(v, 1), 0);
                    }
                    let data = std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(v), LEN);
                    data.copy_from_slice(&values(k));
                    v
                })
                .collect();
            Self { ctx, v }
        }
    }

    fn bits(&self) -> Vec<u64> {
        let data = |v| unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(v), LEN) };
        self.v
            .iter()
            .flat_map(|&v| data(v).iter().map(|x| x.to_bits()))
            .collect()
    }
}

impl Drop for Set {
    fn drop(&mut self) {
        // SAFETY: made in `new`, freed once.
        unsafe {
            self.v.iter().for_each(|&v| sys::N_VDestroy(v));
            sys::SUNContext_Free(&mut self.ctx);
        }
    }
}

/// Runs `op` on both sets; the values it returns and every vector afterwards
/// must have the same bits.
fn same(name: &str, op: impl Fn(&[V]) -> Vec<f64>) {
    let (c, rust) = (Set::new(false), Set::new(true));
    let (from_c, from_rust) = (op(&c.v), op(&rust.v));
    let bits = |r: &[f64]| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&from_c),
        bits(&from_rust),
        "{name}: results {from_c:?} {from_rust:?}"
    );
    assert_eq!(c.bits(), rust.bits(), "{name}: vectors differ");
}

const PAIRS: [(f64, f64); 15] = [
    (1.0, 1.0),
    (1.0, -1.0),
    (-1.0, 1.0),
    (-1.0, -1.0),
    (2.5, 2.5),
    (2.5, -2.5),
    (-2.5, 2.5),
    (1.0, 0.3),
    (0.3, 1.0),
    (-1.0, 0.3),
    (0.3, -1.0),
    (0.7, 0.3),
    (0.0, 0.0),
    (0.0, 1.5),
    (1.5, 0.0),
];

/// (x, y, z) as indices: apart, z = x, z = y, all one.
const ALIASES: [(usize, usize, usize); 4] = [(0, 1, 2), (0, 1, 0), (0, 1, 1), (0, 0, 0)];

#[test]
fn linear_sums_and_scalings_match_the_serial_vector() {
    for (a, b) in PAIRS {
        for (x, y, z) in ALIASES {
            same(&format!("LinearSum({a}, {x}, {b}, {y}, {z})"), |v| {
                unsafe { sys::N_VLinearSum(a, v[x], b, v[y], v[z]) };
                vec![]
            });
        }
        for z in [1, 0] {
            same(&format!("Scale({a}, 0, {z})"), |v| {
                unsafe { sys::N_VScale(a, v[0], v[z]) };
                vec![]
            });
        }
    }
}

#[test]
fn elementwise_operations_and_reductions_match_the_serial_vector() {
    type Op = fn(&[V]) -> Vec<f64>;
    let ops: [(&str, Op); 18] = unsafe {
        [
            ("Const", |v| {
                sys::N_VConst(0.25, v[0]);
                vec![]
            }),
            ("Prod", |v| {
                sys::N_VProd(v[0], v[1], v[2]);
                vec![]
            }),
            ("Div", |v| {
                sys::N_VDiv(v[0], v[1], v[2]);
                vec![]
            }),
            ("Abs", |v| {
                sys::N_VAbs(v[1], v[1]);
                vec![]
            }),
            ("Inv", |v| {
                sys::N_VInv(v[1], v[2]);
                vec![]
            }),
            ("AddConst", |v| {
                sys::N_VAddConst(v[0], -0.1, v[2]);
                vec![]
            }),
            ("DotProd", |v| vec![sys::N_VDotProd(v[0], v[1])]),
            ("MaxNorm", |v| vec![sys::N_VMaxNorm(v[1])]),
            ("WrmsNorm", |v| vec![sys::N_VWrmsNorm(v[0], v[1])]),
            ("WrmsNormMask", |v| {
                vec![sys::N_VWrmsNormMask(v[0], v[1], v[2])]
            }),
            ("Min", |v| vec![sys::N_VMin(v[4])]),
            ("WL2Norm", |v| vec![sys::N_VWL2Norm(v[0], v[2])]),
            ("L1Norm", |v| vec![sys::N_VL1Norm(v[1])]),
            ("Compare", |v| {
                sys::N_VCompare(0.5, v[0], v[2]);
                vec![]
            }),
            ("InvTest", |v| vec![f64::from(sys::N_VInvTest(v[0], v[2]))]),
            ("ConstrMask", |v| {
                vec![f64::from(sys::N_VConstrMask(v[7], v[1], v[2]))]
            }),
            ("MinQuotient", |v| vec![sys::N_VMinQuotient(v[1], v[0])]),
            ("MinQuotient, all zero", |v| {
                sys::N_VConst(0.0, v[3]);
                vec![sys::N_VMinQuotient(v[1], v[3])]
            }),
        ]
    };
    for (name, op) in ops {
        same(name, op);
    }
}

/// Coefficients for up to five terms: distinct, all equal, leading 1.
const COEFFICIENTS: [[f64; 5]; 3] = [
    [0.7, -1.3, 2.0, 0.25, -0.5],
    [1.5, 1.5, 1.5, 1.5, 1.5],
    [1.0, -1.0, 0.5, 1.0, 3.0],
];

#[test]
fn fused_operations_match_the_serial_vector() {
    for c in COEFFICIENTS {
        for n in 1..=5 {
            for z in [6, 0, 2] {
                same(
                    &format!("LinearCombination({c:?}, {n} terms, z = {z})"),
                    |v| {
                        let (mut c, mut x) = (c, [v[0], v[1], v[2], v[3], v[4]]);
                        let code = unsafe {
                            sys::N_VLinearCombination(n, c.as_mut_ptr(), x.as_mut_ptr(), v[z])
                        };
                        vec![f64::from(code)]
                    },
                );
            }
            let n = n.min(3);
            for in_place in [false, true] {
                same(
                    &format!("ScaleAddMulti({c:?}, {n}, in place {in_place})"),
                    |v| {
                        let (mut c, mut y, mut z) = (c, [v[1], v[2], v[3]], [v[4], v[5], v[6]]);
                        let z = if in_place {
                            y.as_mut_ptr()
                        } else {
                            z.as_mut_ptr()
                        };
                        let code = unsafe {
                            sys::N_VScaleAddMulti(n, c.as_mut_ptr(), v[0], y.as_mut_ptr(), z)
                        };
                        vec![f64::from(code)]
                    },
                );
            }
            same(&format!("DotProdMulti({n})"), |v| {
                let (mut y, mut dots) = ([v[1], v[2], v[3]], [0.0; 3]);
                unsafe { sys::N_VDotProdMulti(n, v[0], y.as_mut_ptr(), dots.as_mut_ptr()) };
                dots.to_vec()
            });
        }
    }
}

#[test]
fn array_operations_match_the_serial_vector() {
    for (a, b) in PAIRS {
        for n in 1..=2 {
            for in_place in [false, true] {
                same(
                    &format!("LinearSumVectorArray({a}, {b}, {n}, {in_place})"),
                    |v| {
                        let (mut x, mut y, mut z) = ([v[0], v[1]], [v[2], v[3]], [v[4], v[5]]);
                        let z = if in_place {
                            y.as_mut_ptr()
                        } else {
                            z.as_mut_ptr()
                        };
                        unsafe {
                            sys::N_VLinearSumVectorArray(n, a, x.as_mut_ptr(), b, y.as_mut_ptr(), z)
                        };
                        vec![]
                    },
                );
            }
        }
    }
    for n in 1..=3 {
        same(
            &format!("ScaleVectorArray, ConstVectorArray, norms ({n})"),
            |v| {
                let (mut c, mut x, mut w) =
                    ([2.0, 1.0, -1.0], [v[0], v[1], v[2]], [v[3], v[4], v[5]]);
                let mut norms = [0.0; 6];
                unsafe {
                    sys::N_VWrmsNormVectorArray(
                        n,
                        x.as_mut_ptr(),
                        w.as_mut_ptr(),
                        norms.as_mut_ptr(),
                    );
                    sys::N_VWrmsNormMaskVectorArray(
                        n,
                        x.as_mut_ptr(),
                        w.as_mut_ptr(),
                        v[6],
                        norms[3..].as_mut_ptr(),
                    );
                    sys::N_VScaleVectorArray(n, c.as_mut_ptr(), x.as_mut_ptr(), x.as_mut_ptr());
                    sys::N_VScaleVectorArray(n, c.as_mut_ptr(), x.as_mut_ptr(), w.as_mut_ptr());
                    sys::N_VConstVectorArray(n.min(2), 0.5, x.as_mut_ptr());
                }
                norms.to_vec()
            },
        );
    }
}

#[test]
fn multi_array_operations_match_the_serial_vector() {
    for c in COEFFICIENTS {
        for nvec in 1..=2 {
            for nsum in 1..=4 {
                same(
                    &format!("ScaleAddMultiVectorArray({c:?}, {nvec}, {nsum})"),
                    |v| {
                        let nsum = nsum.min(3);
                        let mut c = c;
                        let mut x = [v[0], v[1]];
                        let (mut y0, mut y1, mut y2) = ([v[2], v[3]], [v[4], v[5]], [v[6], v[2]]);
                        let mut y = [y0.as_mut_ptr(), y1.as_mut_ptr(), y2.as_mut_ptr()];
                        let (mut z0, mut z1, mut z2) = ([v[7], v[1]], [v[3], v[7]], [v[5], v[4]]);
                        let mut z = [z0.as_mut_ptr(), z1.as_mut_ptr(), z2.as_mut_ptr()];
                        let (a, x) = (c.as_mut_ptr(), x.as_mut_ptr());
                        // Apart first, then in place (Y == Z).
                        let codes = unsafe {
                            [
                                sys::N_VScaleAddMultiVectorArray(
                                    nvec,
                                    nsum,
                                    a,
                                    x,
                                    y.as_mut_ptr(),
                                    z.as_mut_ptr(),
                                ),
                                sys::N_VScaleAddMultiVectorArray(
                                    nvec,
                                    nsum,
                                    a,
                                    x,
                                    y.as_mut_ptr(),
                                    y.as_mut_ptr(),
                                ),
                            ]
                        };
                        codes.map(f64::from).to_vec()
                    },
                );
                for in_place in [false, true] {
                    same(
                        &format!("LinearCombinationVectorArray({c:?}, {nvec}, {nsum}, {in_place})"),
                        |v| {
                            let mut c = c;
                            let (mut x0, mut x1, mut x2, mut x3) =
                                ([v[0], v[1]], [v[2], v[3]], [v[4], v[5]], [v[6], v[7]]);
                            let mut z = [v[5], v[6]];
                            let mut x = [
                                x0.as_mut_ptr(),
                                x1.as_mut_ptr(),
                                x2.as_mut_ptr(),
                                x3.as_mut_ptr(),
                            ];
                            let z = if in_place { x[0] } else { z.as_mut_ptr() };
                            let code = unsafe {
                                sys::N_VLinearCombinationVectorArray(
                                    nvec,
                                    nsum as c_int,
                                    c.as_mut_ptr(),
                                    x.as_mut_ptr(),
                                    z,
                                )
                            };
                            vec![f64::from(code)]
                        },
                    );
                }
            }
        }
    }
}
