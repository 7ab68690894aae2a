//! The gecko model pinned against docs/method.md section 2.

use arena::{Arena, ArenaConfig, JOINT_NAMES, N_JOINTS, Pose, Spawn};
use mujoco_rs::prelude::*;

fn one_robot(x: f64, y: f64, yaw: f64) -> Arena {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&[Spawn {
        id: 0,
        pose: Pose::new(x, y, yaw),
    }])
    .expect("rebuild");
    a
}

#[test]
fn has_eight_actuated_hinges_with_ariel_names() {
    let a = one_robot(5.0, 5.0, 0.0);
    let s = a.summary();
    let expected: Vec<String> = JOINT_NAMES.iter().map(|n| format!("r0_{n}")).collect();
    assert_eq!(s.actuators, expected);
    let mut joints = s.joints.clone();
    joints.sort();
    let mut want = expected.clone();
    want.push("r0_root".into());
    want.sort();
    assert_eq!(joints, want);
    // 23 box geoms of the robot plus the floor.
    assert_eq!(s.geoms, 24);
    let m = a.model();
    for (k, name) in expected.iter().enumerate() {
        let jid = m.actuator_trnid()[k][0] as usize;
        assert_eq!(
            m.id_to_name(MjtObjBase::mjOBJ_JOINT, jid),
            Some(name.as_str())
        );
        assert_eq!(m.jnt_type()[jid], MjtJoint::mjJNT_HINGE);
    }
}

#[test]
fn total_mass_is_2_29_kg() {
    let a = one_robot(5.0, 5.0, 0.0);
    let mass = a.summary().robot_mass_kg;
    assert!((mass - 2.29).abs() <= 0.02, "robot mass {mass}");
    // Every body of the robot has mass: nothing was lost on the way through XML.
    let m = a.model();
    for b in 1..m.ffi().nbody as usize {
        assert!(
            m.body_mass()[b] > 0.0,
            "body {:?} is massless",
            m.id_to_name(MjtObjBase::mjOBJ_BODY, b)
        );
    }
}

#[test]
fn anchors_and_axes_match_the_compiled_ariel_gecko() {
    // docs/method.md section 2 table, in the core body's frame.
    let table: [([f64; 3], [f64; 3]); N_JOINTS] = [
        ([0.0, 0.26, -0.05], [0.0, 0.0, 1.0]),
        ([0.0, 0.46, -0.05], [0.0, 0.0, 1.0]),
        ([-0.16, 0.10, -0.05], [0.0, 1.0, 0.0]),
        ([-0.26, 0.10, -0.05], [0.0, 0.0, -1.0]),
        ([0.16, 0.10, -0.05], [0.0, 1.0, 0.0]),
        ([0.26, 0.10, -0.05], [0.0, 0.0, 1.0]),
        ([-0.11, 0.55, -0.05], [0.0, 0.707, 0.707]),
        ([0.11, 0.55, -0.05], [0.0, 0.707, 0.707]),
    ];
    let a = one_robot(5.0, 6.0, 0.0);
    let m = a.model();
    let d = a.data();
    let mut data = MjData::new(m.clone());
    data.copy_state_from_data(d, MjtState::mjSTATE_INTEGRATION as u32)
        .expect("copy");
    data.forward();
    let core = m
        .name_to_id(MjtObjBase::mjOBJ_BODY, "r0_core")
        .expect("core");
    let origin = data.xpos()[core];
    for (k, (anchor, axis)) in table.iter().enumerate() {
        let jid = m.actuator_trnid()[k][0] as usize;
        let xa = data.xanchor()[jid];
        let xx = data.xaxis()[jid];
        for i in 0..3 {
            assert!(
                (xa[i] - origin[i] - anchor[i]).abs() < 1e-6,
                "{} anchor {xa:?}",
                JOINT_NAMES[k]
            );
            assert!(
                (xx[i] - axis[i]).abs() < 1e-3,
                "{} axis {xx:?}",
                JOINT_NAMES[k]
            );
        }
    }
    // The core box is centred at (0, 0.10, 0) in the core frame.
    let core_geom = m
        .name_to_id(MjtObjBase::mjOBJ_GEOM, "r0_core")
        .expect("core geom");
    let g = data.geom_xpos()[core_geom];
    assert!((g[1] - origin[1] - 0.10).abs() < 1e-9 && (g[0] - origin[0]).abs() < 1e-9);
    // At spawn the lowest point sits 0.01 m above the floor (boxes are axis
    // aligned at yaw 0, so the bottom of each is centre z - half height).
    let lowest = (1..m.ffi().ngeom as usize)
        .map(|gid| data.geom_xpos()[gid][2] - m.geom_size()[gid][2])
        .fold(f64::INFINITY, f64::min);
    assert!((lowest - 0.01).abs() < 1e-9, "lowest point {lowest}");
}

#[test]
fn joint_i_and_actuator_i_are_the_same_joint() {
    // Drive one actuator at a time, both ways (one way a leg may push into
    // the floor); the joint angle reported at the same index must be the one
    // that moves, toward the target.
    for k in 0..N_JOINTS {
        let best = [0.8, -0.8]
            .map(|target| {
                let mut a = one_robot(5.0, 5.0, 0.0);
                let mut targets = [0.0; N_JOINTS];
                targets[k] = target;
                a.set_targets(0, &targets).expect("targets");
                for _ in 0..500 {
                    a.step();
                }
                (target, a.state(0).expect("state").joints)
            })
            .into_iter()
            .max_by(|x, y| x.1[k].abs().total_cmp(&y.1[k].abs()))
            .expect("two runs");
        let (target, q) = best;
        let moved = (0..N_JOINTS).max_by(|&i, &j| q[i].abs().total_cmp(&q[j].abs()));
        assert_eq!(moved, Some(k), "driving {} moved {q:?}", JOINT_NAMES[k]);
        // kp = 1 is a weak servo (the neck and spine drag half the body over
        // the floor), so only a clear move toward the target is asked.
        assert!(
            q[k] * target.signum() > 0.03,
            "{} reached only {}",
            JOINT_NAMES[k],
            q[k]
        );
    }
}

#[test]
fn stands_on_the_plane_after_one_second_without_actuation() {
    let mut a = one_robot(12.0, 12.0, 0.7);
    for _ in 0..500 {
        a.step();
    }
    let s = a.state(0).expect("state");
    // Resting on its core and bricks: core origin 0.10 m above the floor
    // (minus contact penetration), not sunk, not flying, not toppled.
    assert!(s.z > 0.08 && s.z < 0.115, "core height {}", s.z);
    assert!(
        (s.x - 12.0).abs() < 0.05 && (s.y - 12.0).abs() < 0.05,
        "{s:?}"
    );
    assert!((s.yaw - 0.7).abs() < 0.05, "yaw {}", s.yaw);
    let d = a.data();
    let m = a.model();
    let core = m
        .name_to_id(MjtObjBase::mjOBJ_BODY, "r0_core")
        .expect("core");
    let zz = d.xmat()[core][8];
    assert!(zz > 0.99, "core tilted: z axis . world z = {zz}");
    for v in d.qvel() {
        assert!(v.abs() < 0.05, "still moving: qvel {:?}", d.qvel());
    }
}
