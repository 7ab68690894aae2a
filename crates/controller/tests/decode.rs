//! Substrate layout, decoding and stepping, checked by hand-made genomes.

use controller::{
    Controller, ControllerError, JOINT_LIMIT, Substrate, SubstrateConfig, SubstrateError, layer_x,
};
use nalgebra::DMatrix;
use neat::{ConnGene, Genome, InnovationTracker, VariationConfig};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A CPPN that is the linear function sum_k w[k] * input_k of its inputs
/// (x1, y1, x2, y2, bias), no hidden nodes.
fn linear(w: [f64; 5]) -> Genome {
    let conns = (0..5u32)
        .map(|s| ConnGene {
            source: s,
            target: neat::OUTPUT_ID,
            weight: w[s as usize],
            enabled: true,
            innovation: u64::from(s),
        })
        .collect();
    Genome::new(Genome::io_nodes(), conns).expect("hand-made genome is valid")
}

fn constant(c: f64) -> Genome {
    linear([0.0, 0.0, 0.0, 0.0, c])
}

fn gecko() -> Substrate {
    SubstrateConfig::default()
        .validate()
        .expect("defaults are valid")
}

#[test]
fn config_defaults_and_strict_parse() {
    let cfg = SubstrateConfig::default();
    assert_eq!(
        (cfg.n_joints, cfg.prune_threshold, cfg.cpg_omega),
        (8, 0.2, 1.0)
    );
    let parsed: SubstrateConfig = serde_json::from_str("{}").expect("empty config");
    assert_eq!(parsed, cfg);
    assert!(serde_json::from_str::<SubstrateConfig>(r#"{"n_joint":8}"#).is_err());
    let bad = |c: SubstrateConfig| c.validate().expect_err("invalid");
    assert_eq!(
        bad(SubstrateConfig {
            n_joints: 0,
            ..cfg.clone()
        }),
        SubstrateError::NoJoints
    );
    assert!(matches!(
        bad(SubstrateConfig {
            prune_threshold: -0.1,
            ..cfg.clone()
        }),
        SubstrateError::PruneThreshold { .. }
    ));
    assert!(matches!(
        bad(SubstrateConfig {
            cpg_omega: f64::INFINITY,
            ..cfg
        }),
        SubstrateError::CpgOmega { .. }
    ));
}

#[test]
fn gecko_substrate_coordinates() {
    let s = gecko();
    assert_eq!(s.n_joints(), 8);
    assert_eq!(s.input_coords().len(), 15);
    assert_eq!(s.hidden_coords().len(), 8);
    assert_eq!(s.output_coords().len(), 8);
    for (layer, y) in [
        (s.input_coords(), -0.5),
        (s.hidden_coords(), 0.0),
        (s.output_coords(), 0.5),
    ] {
        assert!(layer.iter().all(|c| c[1] == y));
        assert_eq!(layer[0][0], -1.0);
        assert_eq!(layer[layer.len() - 1][0], 1.0);
        let step = 2.0 / (layer.len() - 1) as f64;
        for pair in layer.windows(2) {
            assert!((pair[1][0] - pair[0][0] - step).abs() < 1e-12);
        }
    }
    assert!(
        (s.input_coords()[7][0]).abs() < 1e-12,
        "middle input sits at x = 0"
    );
    assert_eq!(layer_x(1), vec![0.0]);
    assert_eq!(layer_x(2), vec![-1.0, 1.0]);
    assert!(layer_x(0).is_empty());
    let one = SubstrateConfig {
        n_joints: 1,
        ..Default::default()
    }
    .validate()
    .expect("valid");
    assert_eq!(one.hidden_coords(), &[[0.0, 0.0]]);
    assert_eq!(one.output_coords(), &[[0.0, 0.5]]);
    assert_eq!(one.input_coords().len(), 8);
}

#[test]
fn small_constant_cppn_gives_all_zero_controller() {
    let mut c = gecko().decode(&constant(0.19));
    assert!(c.is_all_zero());
    assert_eq!(c.nonzero_weights(), 0);
    let mut out = [9.0; 8];
    c.step(&[0.3; 8], 1.7, [1.0, 0.0], &mut out)
        .expect("lengths fit");
    assert_eq!(out, [0.0; 8]);
    // Exactly tau is kept (pruning is |w| < tau).
    let c = gecko().decode(&constant(-0.2));
    assert_eq!(c.nonzero_weights(), 8 * 15 + 8 * 8);
}

#[test]
fn constant_cppn_outputs_by_hand() {
    // Every weight 0.25: s = 0.25 * sum(inputs), hidden_h = tanh(s),
    // out_j = 0.5 * 8 * 0.25 * tanh(s) = tanh(s).
    let mut c = gecko().decode(&constant(0.25));
    assert_eq!(c.nonzero_weights(), 184);
    assert!(c.w_ih().iter().all(|&w| w == 0.25));
    let mut out = [0.0; 8];
    // t = 0: CPG = (0, 1, 0, 1); sum = 8 * 0.1 + 2 + 0.5 - 0.25 + 1 = 4.05.
    c.step(&[0.1; 8], 0.0, [0.5, -0.25], &mut out)
        .expect("lengths fit");
    let expected = (0.25f64 * 4.05).tanh();
    for o in out {
        assert!((o - expected).abs() < 1e-12, "{o} vs {expected}");
    }
    // t = pi/2 with omega 1: CPG = (1, 0, 0, -1); sum = 0 + 1 + 0 + 0 - 1 + 1 = 1.
    c.step(&[0.0; 8], std::f64::consts::FRAC_PI_2, [0.0, 0.0], &mut out)
        .expect("lengths fit");
    let expected = 0.25f64.tanh();
    for o in out {
        assert!((o - expected).abs() < 1e-12, "{o} vs {expected}");
    }
    assert_eq!(c.nan_inputs(), 0);
}

#[test]
fn cpg_frequency_comes_from_config() {
    // omega = 2: at t = pi/4, wt = pi/2, so CPG = (1, 0, 0, -1) as above.
    let s = SubstrateConfig {
        cpg_omega: 2.0,
        ..Default::default()
    }
    .validate()
    .expect("valid");
    let mut c = s.decode(&constant(0.25));
    let mut out = [0.0; 8];
    c.step(&[0.0; 8], std::f64::consts::FRAC_PI_4, [0.0, 0.0], &mut out)
        .expect("lengths fit");
    assert!((out[0] - 0.25f64.tanh()).abs() < 1e-12);
}

#[test]
fn weights_use_source_then_target_coordinates() {
    let s = gecko();
    // w = x2 (target x): rows of hidden/output neurons with |x| < 0.2 pruned.
    let c = s.decode(&linear([0.0, 0.0, 1.0, 0.0, 0.0]));
    let pruned = |x: f64| if x.abs() < 0.2 { 0.0 } else { x };
    let hx = layer_x(8);
    for (h, &x_h) in hx.iter().enumerate() {
        assert!(
            (0..15).all(|i| c.w_ih()[(h, i)] == pruned(x_h)),
            "hidden {h}"
        );
    }
    for (o, &x_o) in hx.iter().enumerate() {
        assert!(
            (0..8).all(|h| c.w_ho()[(o, h)] == pruned(x_o)),
            "output {o}"
        );
    }
    assert_eq!(c.nonzero_weights(), 6 * 15 + 6 * 8);
    // w = x1 (source x): input columns 6, 7, 8 (x = -1/7, 0, 1/7) pruned.
    let c = s.decode(&linear([1.0, 0.0, 0.0, 0.0, 0.0]));
    for (i, &x_i) in layer_x(15).iter().enumerate() {
        assert!((0..8).all(|h| c.w_ih()[(h, i)] == pruned(x_i)), "input {i}");
    }
    assert_eq!((0..15).filter(|&i| c.w_ih()[(0, i)] == 0.0).count(), 3);
    // w = 2 * y1: input layer (y1 = -0.5) gives -1, hidden layer (y1 = 0) 0.
    let c = s.decode(&linear([0.0, 2.0, 0.0, 0.0, 0.0]));
    assert!(c.w_ih().iter().all(|&w| w == -1.0));
    assert!(c.w_ho().iter().all(|&w| w == 0.0));
    // w = y2 - y1 = 0.5 in both layers.
    let c = s.decode(&linear([0.0, -1.0, 0.0, 1.0, 0.0]));
    assert!(c.w_ih().iter().chain(c.w_ho().iter()).all(|&w| w == 0.5));
}

#[test]
fn outputs_are_clipped_to_the_joint_range() {
    // Every weight 1: out_j = 0.5 * 8 * tanh(sum) = 4 tanh(sum).
    let mut out = [0.0; 8];
    let mut c = gecko().decode(&constant(1.0));
    c.step(&[1.0; 8], 0.0, [0.0, 0.0], &mut out)
        .expect("lengths fit");
    assert_eq!(out, [JOINT_LIMIT; 8]);
    c.step(&[-5.0; 8], 0.0, [0.0, 0.0], &mut out)
        .expect("lengths fit");
    assert_eq!(out, [-JOINT_LIMIT; 8]);
    // A small sum stays unclipped: angles -0.35 each (-2.8), CPG (0, 1, 0,
    // 1) and bias 1 give sum 0.2, so out = 4 tanh(0.2) = 0.789...
    c.step(&[-0.35; 8], 0.0, [0.0, 0.0], &mut out)
        .expect("lengths fit");
    let expected = 4.0 * (3.0f64 - 2.8).tanh();
    assert!(
        (out[0] - expected).abs() < 1e-12,
        "{} vs {expected}",
        out[0]
    );
}

#[test]
fn non_finite_inputs_are_zeroed_and_counted() {
    let mut c = gecko().decode(&constant(0.25));
    let mut clean = [0.0; 8];
    let mut dirty = [0.0; 8];
    let mut angles = [0.1; 8];
    c.step(
        &{
            let mut a = angles;
            a[2] = 0.0;
            a[5] = 0.0;
            a
        },
        0.0,
        [0.0, 0.5],
        &mut clean,
    )
    .expect("lengths fit");
    angles[2] = f64::NAN;
    angles[5] = f64::NEG_INFINITY;
    c.step(&angles, 0.0, [f64::NAN, 0.5], &mut dirty)
        .expect("lengths fit");
    assert_eq!(c.nan_inputs(), 3);
    assert_eq!(clean, dirty);
    // Non-finite time: all four CPG signals are replaced.
    c.step(&[0.0; 8], f64::INFINITY, [0.0, 0.0], &mut dirty)
        .expect("lengths fit");
    assert_eq!(c.nan_inputs(), 7);
    assert!(dirty.iter().all(|o| o.is_finite()));
    // Huge finite inputs still give finite, clipped outputs.
    let mut big = gecko().decode(&linear([3.0, -2.0, 1.0, 5.0, -4.0]));
    big.step(&[f64::MAX; 8], 1e300, [-f64::MAX, f64::MAX], &mut dirty)
        .expect("lengths fit");
    assert!(
        dirty
            .iter()
            .all(|o| o.is_finite() && o.abs() <= JOINT_LIMIT)
    );
}

#[test]
fn wrong_lengths_are_errors_and_leave_out_untouched() {
    let mut c = gecko().decode(&constant(1.0));
    let mut out = [7.0; 8];
    assert_eq!(
        c.step(&[0.0; 7], 0.0, [0.0, 0.0], &mut out),
        Err(ControllerError::JointAngles {
            expected: 8,
            found: 7
        })
    );
    let mut short = [7.0; 3];
    assert_eq!(
        c.step(&[0.0; 8], 0.0, [0.0, 0.0], &mut short),
        Err(ControllerError::Outputs {
            expected: 8,
            found: 3
        })
    );
    assert_eq!(out, [7.0; 8]);
    assert_eq!(short, [7.0; 3]);
}

#[test]
fn from_weights_checks_shapes_and_values() {
    let ok =
        Controller::from_weights(DMatrix::zeros(4, 9), DMatrix::zeros(2, 4), 1.0).expect("fits");
    assert_eq!((ok.n_joints(), ok.n_inputs(), ok.n_hidden()), (2, 9, 4));
    for (ih, ho) in [((4, 8), (2, 4)), ((3, 9), (2, 4)), ((0, 7), (0, 0))] {
        let e =
            Controller::from_weights(DMatrix::zeros(ih.0, ih.1), DMatrix::zeros(ho.0, ho.1), 1.0)
                .expect_err("bad shape");
        assert!(matches!(e, ControllerError::Shape { .. }), "{e}");
    }
    let mut w = DMatrix::zeros(2, 2);
    w[(1, 0)] = f64::NAN;
    let e = Controller::from_weights(DMatrix::zeros(2, 9), w, 1.0).expect_err("NaN weight");
    assert!(
        matches!(
            e,
            ControllerError::NonFiniteWeight {
                matrix: "W_ho",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let e = Controller::from_weights(DMatrix::zeros(2, 9), DMatrix::zeros(2, 2), f64::NAN)
        .expect_err("NaN omega");
    assert!(matches!(e, ControllerError::CpgOmega { .. }), "{e}");
}

fn random_genome(seed: u64) -> Genome {
    let cfg = VariationConfig {
        add_connection_prob: 0.5,
        add_node_prob: 0.5,
        ..Default::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tracker = InnovationTracker::new();
    let mut g = Genome::random(&cfg, &mut tracker, &mut rng);
    for _ in 0..10 {
        g.mutate(&cfg, &mut tracker, &mut rng);
    }
    g
}

#[test]
fn decode_is_deterministic() {
    let s = gecko();
    for seed in 0..20 {
        let g = random_genome(seed);
        let a = s.decode(&g);
        let b = s.decode(&Genome::from_json(&g.to_json()).expect("round trip"));
        let bits = |c: &Controller| {
            c.w_ih()
                .iter()
                .chain(c.w_ho().iter())
                .map(|w| w.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b));
        let (mut a, mut b) = (a, b);
        let (mut oa, mut ob) = ([0.0; 8], [0.0; 8]);
        for k in 0..100 {
            let t = f64::from(k) * 0.002;
            a.step(&[0.1; 8], t, [0.6, -0.8], &mut oa)
                .expect("lengths fit");
            b.step(&[0.1; 8], t, [0.6, -0.8], &mut ob)
                .expect("lengths fit");
            assert_eq!(oa.map(f64::to_bits), ob.map(f64::to_bits));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn outputs_always_finite_and_in_range(
        seed in any::<u64>(),
        angles in proptest::collection::vec(-10.0f64..10.0, 8),
        t in 0.0f64..1e4,
        dir in (-1.0f64..1.0, -1.0f64..1.0),
    ) {
        let mut c = gecko().decode(&random_genome(seed));
        let mut out = [0.0; 8];
        c.step(&angles, t, [dir.0, dir.1], &mut out).expect("lengths fit");
        prop_assert!(out.iter().all(|o| o.is_finite() && o.abs() <= JOINT_LIMIT));
        prop_assert!(c.w_ih().iter().chain(c.w_ho().iter()).all(|w| *w == 0.0 || w.abs() >= 0.2));
    }
}

#[test]
fn qpos_input_order_moves_each_joint_input_to_its_qpos_column() {
    let actuator = SubstrateConfig::default().validate().expect("substrate");
    let qpos = SubstrateConfig {
        joint_input_order: controller::JointInputOrder::Qpos,
        ..SubstrateConfig::default()
    }
    .validate()
    .expect("substrate");
    let (a, q) = (actuator.input_coords(), qpos.input_coords());
    for (k, &place) in controller::GECKO_QPOS_PLACE.iter().enumerate() {
        assert_eq!(q[k], a[place], "joint {k}");
    }
    // The other inputs and both other layers stay.
    assert_eq!(q[8..], a[8..]);
    assert_eq!(qpos.output_coords(), actuator.output_coords());
    // Neck and spine keep their columns; the legs move.
    assert_eq!((q[0], q[1]), (a[0], a[1]));
    assert_ne!(q[2], a[2]);
}
