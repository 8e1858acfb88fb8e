//! The ODE y' = f(t, y) as diffsol equations whose sparse Jacobian has a pattern given by the caller
//! (for [`super::integrate_implicit_with_pattern`]), so that building the solver does not probe the
//! Jacobian-vector product column by column.
//!
//! diffsol's builder (`OdeBuilder::build`) always finds the pattern of a closure right-hand side by
//! propagating NaN through the product, one probe per column: O(N^2) work for N components. Here the
//! equations are a type of ours, handed to `OdeBuilder::build_from_eqn`: the right-hand side operator
//! reports the given pattern (`jacobian_sparsity`) and assembles the Jacobian in it from one product per
//! colour of the column-intersection graph (diffsol's `JacobianColoring`). The initial state and the root
//! functions are the same closures the builder would wrap; there is no mass matrix, output or reset.
//!
//! The types are concrete (faer sparse matrix, f64): the dense path has no use for a pattern.

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    ConstantOp, FaerContext, FaerSparseMat, FaerVec, JacobianColoring, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeEquations, OdeEquationsRef, Op, ParameterisedOp, UnitCallable, Vector,
};

/// The matrix type of the Jacobian.
type Mat = FaerSparseMat<f64>;
/// Its vector type.
type Vec64 = FaerVec<f64>;

/// y' = f(t, y) with roots g(t, y) and a known Jacobian pattern; the closures take diffsol's argument
/// order (state, parameters, time, ...), the parameters being empty.
pub(super) struct Equations<F, J, G> {
    rhs: F,
    jvp: J,
    roots: G,
    nroots: usize,
    y0: Vec<f64>,
    sparsity: <Mat as Matrix>::Sparsity,
    coloring: JacobianColoring<Mat>,
    /// The (empty) parameter vector.
    p: Vec64,
    ctx: FaerContext,
}

impl<F, J, G> Equations<F, J, G>
where
    F: Fn(&[f64], &[f64], f64, &mut [f64]),
    J: Fn(&[f64], &[f64], f64, &[f64], &mut [f64]),
    G: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    /// Equations of the state `y0` (its length is the dimension) with `nroots` root functions and the
    /// Jacobian pattern `non_zeros`: (row, column) pairs below the dimension, in column-major order
    /// without duplicates (the order fixes the greedy colouring, as in diffsol's own probe).
    pub(super) fn new(
        rhs: F,
        jvp: J,
        roots: G,
        nroots: usize,
        y0: Vec<f64>,
        non_zeros: &[(usize, usize)],
    ) -> Result<Self, diffsol::LaError> {
        let n = y0.len();
        let ctx = FaerContext::default();
        let sparsity = <<Mat as Matrix>::Sparsity as MatrixSparsity<Mat>>::try_from_indices(
            n,
            n,
            non_zeros.to_vec(),
        )?;
        let coloring = JacobianColoring::new(&sparsity, non_zeros, ctx);
        Ok(Self {
            rhs,
            jvp,
            roots,
            nroots,
            y0,
            sparsity,
            coloring,
            p: Vec64::zeros(0, ctx),
            ctx,
        })
    }
}

/// The right-hand side f(t, y), with its Jacobian in the given pattern.
pub(super) struct Rhs<'a, F, J, G>(&'a Equations<F, J, G>);
/// The root functions g(t, y).
pub(super) struct Roots<'a, F, J, G>(&'a Equations<F, J, G>);
/// The initial state.
pub(super) struct Init<'a, F, J, G>(&'a Equations<F, J, G>);

/// `Op` for the equations and each operator: f64, faer sparse, no parameters; `$nout` is the number of
/// outputs given the equations `$e`.
macro_rules! impl_op {
    ($ty:ty, $e:ident => $eqn:expr, $nout:expr) => {
        impl<F, J, G> Op for $ty {
            type T = f64;
            type V = Vec64;
            type M = Mat;
            type C = FaerContext;
            fn context(&self) -> &FaerContext {
                let $e = self;
                &$eqn.ctx
            }
            fn nstates(&self) -> usize {
                let $e = self;
                $eqn.y0.len()
            }
            fn nout(&self) -> usize {
                let $e = self;
                $nout
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}

impl_op!(Equations<F, J, G>, e => e, e.y0.len());
impl_op!(Rhs<'_, F, J, G>, e => e.0, e.0.y0.len());
impl_op!(Roots<'_, F, J, G>, e => e.0, e.0.nroots);
impl_op!(Init<'_, F, J, G>, e => e.0, e.0.y0.len());

impl<F, J, G> NonLinearOp for Rhs<'_, F, J, G>
where
    F: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn call_inplace(&self, x: &Vec64, t: f64, y: &mut Vec64) {
        let e = self.0;
        y.for_each_batch_host([x, &e.p], |y, [x, p], _| (e.rhs)(x, p, t, y));
    }
}

impl<F, J, G> NonLinearOpJacobian for Rhs<'_, F, J, G>
where
    F: Fn(&[f64], &[f64], f64, &mut [f64]),
    J: Fn(&[f64], &[f64], f64, &[f64], &mut [f64]),
{
    fn jac_mul_inplace(&self, x: &Vec64, t: f64, v: &Vec64, y: &mut Vec64) {
        let e = self.0;
        y.for_each_batch_host([x, &e.p, v], |y, [x, p, v], _| (e.jvp)(x, p, t, v, y));
    }
    fn jacobian_inplace(&self, x: &Vec64, t: f64, y: &mut Mat) {
        self.0.coloring.jacobian_inplace(self, x, t, y);
    }
    fn jacobian_sparsity(&self) -> Option<<Mat as Matrix>::Sparsity> {
        Some(self.0.sparsity.clone())
    }
}

impl<F, J, G> NonLinearOp for Roots<'_, F, J, G>
where
    G: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn call_inplace(&self, x: &Vec64, t: f64, y: &mut Vec64) {
        let e = self.0;
        y.for_each_batch_host([x, &e.p], |y, [x, p], _| (e.roots)(x, p, t, y));
    }
}

impl<F, J, G> ConstantOp for Init<'_, F, J, G> {
    fn call_inplace(&self, _t: f64, y: &mut Vec64) {
        let y0 = &self.0.y0;
        y.for_each_batch_host([], |y, [], _| y.copy_from_slice(y0));
    }
}

impl<'a, F, J, G> OdeEquationsRef<'a> for Equations<F, J, G>
where
    F: Fn(&[f64], &[f64], f64, &mut [f64]),
    J: Fn(&[f64], &[f64], f64, &[f64], &mut [f64]),
    G: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    // no mass, output or reset: diffsol's unit operator names their types, never called
    type Mass = ParameterisedOp<'a, UnitCallable<Mat>>;
    type Rhs = Rhs<'a, F, J, G>;
    type Root = Roots<'a, F, J, G>;
    type Init = Init<'a, F, J, G>;
    type Out = ParameterisedOp<'a, UnitCallable<Mat>>;
    type Reset = ParameterisedOp<'a, UnitCallable<Mat>>;
}

impl<F, J, G> OdeEquations for Equations<F, J, G>
where
    F: Fn(&[f64], &[f64], f64, &mut [f64]),
    J: Fn(&[f64], &[f64], f64, &[f64], &mut [f64]),
    G: Fn(&[f64], &[f64], f64, &mut [f64]),
{
    fn rhs(&self) -> Rhs<'_, F, J, G> {
        Rhs(self)
    }
    fn mass(&self) -> Option<ParameterisedOp<'_, UnitCallable<Mat>>> {
        None
    }
    fn root(&self) -> Option<Roots<'_, F, J, G>> {
        Some(Roots(self))
    }
    fn init(&self) -> Init<'_, F, J, G> {
        Init(self)
    }
    fn set_params(&mut self, _p: &Vec64) {}
    fn get_params(&self, _p: &mut Vec64) {}
}
