//! The decoded two-layer controller with CPG inputs.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{DMatrix, DVector};

use crate::error::ControllerError;
use crate::substrate::EXTRA_INPUTS;

/// Joint target limit, rad: outputs are clipped to [-pi/2, pi/2], the
/// gecko servos' control range.
pub const JOINT_LIMIT: f64 = FRAC_PI_2;
/// Output gain: outputs = `OUTPUT_GAIN` * (W_ho . hidden) before clipping.
pub const OUTPUT_GAIN: f64 = 0.5;

/// A decoded controller: hidden = tanh(W_ih . inputs), outputs = 0.5 *
/// (W_ho . hidden) clipped to [-pi/2, pi/2]. No neuron biases beyond the
/// bias input.
///
/// Holds its input, hidden and output buffers, so [`Controller::step`]
/// allocates nothing. Stateless between steps apart from the NaN counter:
/// the output depends only on the step's arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    w_ih: DMatrix<f64>,
    w_ho: DMatrix<f64>,
    cpg_omega: f64,
    inputs: DVector<f64>,
    hidden: DVector<f64>,
    outputs: DVector<f64>,
    nan_inputs: u64,
}

impl Controller {
    /// A controller from explicit weights: `w_ih` is h x (n + 7), `w_ho`
    /// n x h, n >= 1, all weights finite; `cpg_omega` in rad/s.
    pub fn from_weights(
        w_ih: DMatrix<f64>,
        w_ho: DMatrix<f64>,
        cpg_omega: f64,
    ) -> Result<Controller, ControllerError> {
        let n = w_ho.nrows();
        if n == 0 || w_ih.ncols() != n + EXTRA_INPUTS || w_ih.nrows() != w_ho.ncols() {
            return Err(ControllerError::Shape {
                ih_rows: w_ih.nrows(),
                ih_cols: w_ih.ncols(),
                ho_rows: w_ho.nrows(),
                ho_cols: w_ho.ncols(),
            });
        }
        for (matrix, m) in [("W_ih", &w_ih), ("W_ho", &w_ho)] {
            for col in 0..m.ncols() {
                for row in 0..m.nrows() {
                    let value = m[(row, col)];
                    if !value.is_finite() {
                        return Err(ControllerError::NonFiniteWeight {
                            matrix,
                            row,
                            col,
                            value,
                        });
                    }
                }
            }
        }
        if !cpg_omega.is_finite() {
            return Err(ControllerError::CpgOmega { value: cpg_omega });
        }
        Ok(Controller {
            inputs: DVector::zeros(w_ih.ncols()),
            hidden: DVector::zeros(w_ih.nrows()),
            outputs: DVector::zeros(n),
            w_ih,
            w_ho,
            cpg_omega,
            nan_inputs: 0,
        })
    }

    /// One control step: writes the n joint position targets (rad) into
    /// `out`.
    ///
    /// `joint_angles` (rad, actuator order) must hold n values and `out` n
    /// slots, else an error is returned and `out` is untouched. `t` is
    /// simulation time in seconds, `direction` the movement-bias vector.
    /// Inputs are [joint angles, sin wt, cos wt, sin 2wt, cos 2wt, dir x,
    /// dir y, 1]; any non-finite input value is replaced by 0 and counted
    /// in [`Controller::nan_inputs`]. Outputs are always finite and in
    /// [-pi/2, pi/2].
    pub fn step(
        &mut self,
        joint_angles: &[f64],
        t: f64,
        direction: [f64; 2],
        out: &mut [f64],
    ) -> Result<(), ControllerError> {
        self.step_with_cpg(joint_angles, cpg_signals(self.cpg_omega, t), direction, out)
    }

    /// [`Controller::step`] with the four CPG signals given, e.g. computed
    /// once per control step with [`cpg_signals`] for every controller of a
    /// window that shares the substrate's `cpg_omega` (they depend on time
    /// alone). Same result as `step` for the same time.
    pub fn step_with_cpg(
        &mut self,
        joint_angles: &[f64],
        cpg: [f64; 4],
        direction: [f64; 2],
        out: &mut [f64],
    ) -> Result<(), ControllerError> {
        let n = self.outputs.len();
        if joint_angles.len() != n {
            return Err(ControllerError::JointAngles {
                expected: n,
                found: joint_angles.len(),
            });
        }
        if out.len() != n {
            return Err(ControllerError::Outputs {
                expected: n,
                found: out.len(),
            });
        }
        let extra = [
            cpg[0],
            cpg[1],
            cpg[2],
            cpg[3],
            direction[0],
            direction[1],
            1.0,
        ];
        let inputs = self.inputs.as_mut_slice();
        inputs[..n].copy_from_slice(joint_angles);
        inputs[n..].copy_from_slice(&extra);
        // The common case, every input finite, costs one branch-free scan.
        if !inputs.iter().all(|v| v.is_finite()) {
            for v in inputs.iter_mut().filter(|v| !v.is_finite()) {
                *v = 0.0;
                self.nan_inputs += 1;
            }
        }
        // The gecko's shape (8 joints: 15 inputs, 8 hidden) takes a path
        // with sizes known at compile time, which the compiler unrolls and
        // vectorizes; the general gemv's per-column overhead is most of a
        // step otherwise. Both sum each row over the columns in order.
        if !gecko_matvec(&self.w_ih, &self.inputs, self.hidden.as_mut_slice(), 1.0) {
            self.hidden.gemv(1.0, &self.w_ih, &self.inputs, 0.0);
        }
        self.hidden.apply(|h| *h = fast_tanh(*h));
        if !gecko_matvec(
            &self.w_ho,
            &self.hidden,
            self.outputs.as_mut_slice(),
            OUTPUT_GAIN,
        ) {
            self.outputs
                .gemv(OUTPUT_GAIN, &self.w_ho, &self.hidden, 0.0);
        }
        for (o, &v) in out.iter_mut().zip(self.outputs.iter()) {
            // NaN only if huge finite inputs overflowed into inf - inf.
            *o = if v.is_nan() {
                0.0
            } else {
                v.clamp(-JOINT_LIMIT, JOINT_LIMIT)
            };
        }
        Ok(())
    }

    /// Number of joints n (outputs).
    pub fn n_joints(&self) -> usize {
        self.outputs.len()
    }

    /// Number of inputs, n + 7.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of hidden units.
    pub fn n_hidden(&self) -> usize {
        self.hidden.len()
    }

    /// Input -> hidden weights, hidden x inputs.
    pub fn w_ih(&self) -> &DMatrix<f64> {
        &self.w_ih
    }

    /// Hidden -> output weights, outputs x hidden.
    pub fn w_ho(&self) -> &DMatrix<f64> {
        &self.w_ho
    }

    /// CPG base angular frequency, rad/s.
    pub fn cpg_omega(&self) -> f64 {
        self.cpg_omega
    }

    /// Number of nonzero weights over both matrices.
    pub fn nonzero_weights(&self) -> usize {
        self.w_ih
            .iter()
            .chain(self.w_ho.iter())
            .filter(|w| **w != 0.0)
            .count()
    }

    /// Whether every weight is zero (all pruned): such a controller
    /// always outputs 0, so the robot holds its joints at rest.
    pub fn is_all_zero(&self) -> bool {
        self.nonzero_weights() == 0
    }

    /// How many non-finite input values have been replaced by 0 so far.
    pub fn nan_inputs(&self) -> u64 {
        self.nan_inputs
    }
}

/// y = gain * (W . x) for the gecko's matrix shapes (8 x 15 and 8 x 8),
/// with W column-major as nalgebra stores it; false (nothing written) for
/// any other shape.
#[inline]
fn gecko_matvec(w: &DMatrix<f64>, x: &DVector<f64>, y: &mut [f64], gain: f64) -> bool {
    const ROWS: usize = 8;
    fn fixed<const COLS: usize>(w: &[f64], x: &[f64], y: &mut [f64], gain: f64) {
        let Ok(x) = <&[f64; COLS]>::try_from(x) else {
            return;
        };
        let mut acc = [0.0; ROWS];
        for (col, &xc) in w.chunks_exact(ROWS).zip(x) {
            let Ok(col) = <&[f64; ROWS]>::try_from(col) else {
                return;
            };
            let xc = gain * xc;
            for r in 0..ROWS {
                acc[r] += col[r] * xc;
            }
        }
        y.copy_from_slice(&acc);
    }
    if w.nrows() != ROWS || y.len() != ROWS || x.len() != w.ncols() {
        return false;
    }
    match w.ncols() {
        15 => fixed::<15>(w.as_slice(), x.as_slice(), y, gain),
        8 => fixed::<8>(w.as_slice(), x.as_slice(), y, gain),
        _ => return false,
    }
    true
}

/// The four CPG inputs at time `t` (s) for base angular frequency `omega`
/// (rad/s): sin(wt), cos(wt), sin(2wt), cos(2wt). One sin_cos and the
/// double-angle identities: the step's cost is its transcendental calls.
pub fn cpg_signals(omega: f64, t: f64) -> [f64; 4] {
    let (s1, c1) = (omega * t).sin_cos();
    [s1, c1, 2.0 * s1 * c1, c1 * c1 - s1 * s1]
}

/// tanh(x) from one exp: (e - 1) / (e + 1) with e = exp(2x), x clamped to
/// +-20 where tanh is +-1 to double precision. Within 3e-16 of libm's tanh
/// and about twice as fast, which matters at 8 calls per robot-step.
#[inline]
fn fast_tanh(x: f64) -> f64 {
    // NaN passes through (clamp and exp keep it).
    let e = (2.0 * x.clamp(-20.0, 20.0)).exp();
    (e - 1.0) / (e + 1.0)
}

#[cfg(test)]
mod tests {
    use super::fast_tanh;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn gecko_matvec_equals_the_general_gemv() {
        for (rows, cols) in [(8, 15), (8, 8)] {
            let w = DMatrix::from_fn(rows, cols, |r, c| {
                ((r * 31 + c * 17) % 13) as f64 * 0.37 - 2.1
            });
            let x = DVector::from_fn(cols, |i, _| (i as f64 * 0.9).sin());
            for gain in [1.0, 0.5] {
                let mut fast = vec![0.0; rows];
                assert!(super::gecko_matvec(&w, &x, &mut fast, gain));
                let mut general = DVector::zeros(rows);
                general.gemv(gain, &w, &x, 0.0);
                for (a, b) in fast.iter().zip(general.iter()) {
                    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
                }
            }
        }
        // Other shapes take the general path.
        let w = DMatrix::zeros(6, 13);
        assert!(!super::gecko_matvec(
            &w,
            &DVector::zeros(13),
            &mut [0.0; 6],
            1.0
        ));
    }

    #[test]
    fn fast_tanh_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -40_000..=40_000 {
            let x = i as f64 * 1e-3;
            worst = worst.max((fast_tanh(x) - x.tanh()).abs());
        }
        assert!(worst < 1e-15, "{worst}");
        assert_eq!(fast_tanh(1e300), 1.0);
        assert_eq!(fast_tanh(-1e300), -1.0);
        assert_eq!(fast_tanh(f64::INFINITY), 1.0);
        assert!(fast_tanh(f64::NAN).is_nan());
    }
}
