//! Typed errors of the substrate and the controller.

/// Why a [`crate::SubstrateConfig`] cannot make a substrate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SubstrateError {
    /// `n_joints` is 0.
    #[error("substrate.n_joints = 0: the robot needs at least one joint")]
    NoJoints,
    /// `prune_threshold` is negative or not finite.
    #[error("substrate.prune_threshold = {value}: must be finite and >= 0")]
    PruneThreshold {
        /// Offending value.
        value: f64,
    },
    /// `cpg_omega` is not finite.
    #[error("substrate.cpg_omega = {value} rad/s: must be finite")]
    CpgOmega {
        /// Offending value.
        value: f64,
    },
    /// `joint_input_order: qpos` on a robot other than the 8-joint gecko.
    #[error(
        "substrate.joint_input_order = qpos needs substrate.n_joints = 8 (the gecko's qpos order), got {n_joints}; allowed: actuator, or qpos with 8 joints"
    )]
    QposOrder {
        /// The configured joint count.
        n_joints: usize,
    },
}

/// Why a controller call was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// `joint_angles` has the wrong length.
    #[error("controller has {expected} joints but got {found} joint angles")]
    JointAngles {
        /// The controller's joint count.
        expected: usize,
        /// Length of the slice passed.
        found: usize,
    },
    /// The output slice has the wrong length.
    #[error("controller has {expected} outputs but the output slice holds {found}")]
    Outputs {
        /// The controller's joint count.
        expected: usize,
        /// Length of the slice passed.
        found: usize,
    },
    /// Weight matrices of inconsistent shapes were given.
    #[error(
        "weight shapes do not fit: W_ih is {ih_rows}x{ih_cols}, W_ho is {ho_rows}x{ho_cols} (need W_ih = h x (n+7), W_ho = n x h, n >= 1)"
    )]
    Shape {
        /// Rows of W_ih.
        ih_rows: usize,
        /// Columns of W_ih.
        ih_cols: usize,
        /// Rows of W_ho.
        ho_rows: usize,
        /// Columns of W_ho.
        ho_cols: usize,
    },
    /// A given weight is NaN or infinite.
    #[error("weight {matrix}[{row}, {col}] = {value} is not finite")]
    NonFiniteWeight {
        /// `"W_ih"` or `"W_ho"`.
        matrix: &'static str,
        /// Row index.
        row: usize,
        /// Column index.
        col: usize,
        /// The weight.
        value: f64,
    },
    /// The CPG angular frequency is not finite.
    #[error("cpg_omega = {value} rad/s: must be finite")]
    CpgOmega {
        /// Offending value.
        value: f64,
    },
}
