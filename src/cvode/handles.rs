//! One RAII type per SUNDIALS handle. Each frees its C object in `Drop`.
//!
//! The integrator owns these in a field order that drops the CVODE memory
//! first and the context last, the reverse of creation, as the SUNDIALS
//! examples do.

use std::os::raw::c_void;
use std::ptr::{self, NonNull};

use sundials_sys as sys;

use super::error::CvodeError;

/// A `SUNContext`: every other SUNDIALS object is created within one.
pub struct Context(sys::SUNContext);

impl Context {
    pub fn new() -> Result<Self, CvodeError> {
        let mut ctx: sys::SUNContext = ptr::null_mut();
        // SAFETY: SUNContext_Create writes a fresh context into `ctx`; the
        // communicator argument is ignored in non-MPI builds and may be NULL.
        let code = unsafe { sys::SUNContext_Create(ptr::null_mut(), &mut ctx) };
        if code != 0 || ctx.is_null() {
            return Err(CvodeError::Alloc { function: "SUNContext_Create" });
        }
        Ok(Self(ctx))
    }

    pub fn raw(&self) -> sys::SUNContext {
        self.0
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: the context was created by SUNContext_Create and is freed once.
        unsafe {
            sys::SUNContext_Free(&mut self.0);
        }
    }
}

/// A serial `N_Vector` that owns its data.
pub struct Vector {
    raw: sys::N_Vector,
    len: usize,
}

impl Vector {
    pub fn new(ctx: &Context, len: usize) -> Result<Self, CvodeError> {
        // SAFETY: plain constructor; NULL is checked below.
        let raw = unsafe { sys::N_VNew_Serial(len as sys::sunindextype, ctx.raw()) };
        if raw.is_null() {
            return Err(CvodeError::Alloc { function: "N_VNew_Serial" });
        }
        Ok(Self { raw, len })
    }

    pub fn from_slice(ctx: &Context, values: &[f64]) -> Result<Self, CvodeError> {
        let mut v = Self::new(ctx, values.len())?;
        v.as_mut_slice().copy_from_slice(values);
        Ok(v)
    }

    pub fn raw(&self) -> sys::N_Vector {
        self.raw
    }

    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: a serial vector owns `len` contiguous reals.
        unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(self.raw), self.len) }
    }

    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as above; `&mut self` guarantees exclusive access.
        unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(self.raw), self.len) }
    }
}

impl Drop for Vector {
    fn drop(&mut self) {
        // SAFETY: created by N_VNew_Serial, destroyed once.
        unsafe { sys::N_VDestroy(self.raw) }
    }
}

/// A dense `SUNMatrix` (the Jacobian storage of the dense linear solver).
pub struct DenseMatrix(sys::SUNMatrix);

impl DenseMatrix {
    pub fn new(ctx: &Context, n: usize) -> Result<Self, CvodeError> {
        let n = n as sys::sunindextype;
        // SAFETY: plain constructor; NULL is checked below.
        let raw = unsafe { sys::SUNDenseMatrix(n, n, ctx.raw()) };
        if raw.is_null() {
            return Err(CvodeError::Alloc { function: "SUNDenseMatrix" });
        }
        Ok(Self(raw))
    }

    pub fn raw(&self) -> sys::SUNMatrix {
        self.0
    }
}

impl Drop for DenseMatrix {
    fn drop(&mut self) {
        // SAFETY: created by SUNDenseMatrix, destroyed once.
        unsafe { sys::SUNMatDestroy(self.0) }
    }
}

/// The dense direct `SUNLinearSolver`.
pub struct LinearSolver(sys::SUNLinearSolver);

impl LinearSolver {
    pub fn dense(ctx: &Context, template: &Vector, matrix: &DenseMatrix) -> Result<Self, CvodeError> {
        // SAFETY: both arguments are live objects of matching size.
        let raw = unsafe { sys::SUNLinSol_Dense(template.raw(), matrix.raw(), ctx.raw()) };
        if raw.is_null() {
            return Err(CvodeError::Alloc { function: "SUNLinSol_Dense" });
        }
        Ok(Self(raw))
    }

    pub fn raw(&self) -> sys::SUNLinearSolver {
        self.0
    }
}

impl Drop for LinearSolver {
    fn drop(&mut self) {
        // SAFETY: created by SUNLinSol_Dense, freed once.
        unsafe {
            sys::SUNLinSolFree(self.0);
        }
    }
}

/// The CVODE integrator memory block.
pub struct CvodeMem(NonNull<c_void>);

impl CvodeMem {
    pub fn new(ctx: &Context, lmm: std::os::raw::c_int) -> Result<Self, CvodeError> {
        // SAFETY: plain constructor; NULL is checked below.
        let raw = unsafe { sys::CVodeCreate(lmm, ctx.raw()) };
        NonNull::new(raw)
            .map(Self)
            .ok_or(CvodeError::Alloc { function: "CVodeCreate" })
    }

    pub fn raw(&self) -> *mut c_void {
        self.0.as_ptr()
    }
}

impl Drop for CvodeMem {
    fn drop(&mut self) {
        let mut raw = self.0.as_ptr();
        // SAFETY: created by CVodeCreate, freed once.
        unsafe { sys::CVodeFree(&mut raw) }
    }
}

/// A heap block whose address never changes, handed to C as `user_data`.
///
/// It is kept as a raw pointer (not a `Box` field) so that Rust never holds a
/// unique borrow that would alias the pointer CVODE passes back to callbacks.
pub struct Pinned<T>(NonNull<T>);

impl<T> Pinned<T> {
    pub fn new(value: T) -> Self {
        Self(NonNull::from(Box::leak(Box::new(value))))
    }

    pub fn as_ptr(&self) -> *mut T {
        self.0.as_ptr()
    }

    pub fn get(&self) -> &T {
        // SAFETY: the pointer is live until Drop; callbacks only run inside
        // CVODE calls, during which no Rust reference from here is held.
        unsafe { self.0.as_ref() }
    }

    pub fn get_mut(&mut self) -> &mut T {
        // SAFETY: as for `get`, with exclusive access through `&mut self`.
        unsafe { self.0.as_mut() }
    }
}

impl<T> Drop for Pinned<T> {
    fn drop(&mut self) {
        // SAFETY: the pointer came from Box::leak and is reclaimed once.
        unsafe { drop(Box::from_raw(self.0.as_ptr())) }
    }
}
