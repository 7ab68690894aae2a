//! The shared arena: rosters, rebuilds, stepping, periodic wrap, bad input.

use arena::{Arena, ArenaConfig, ArenaError, N_JOINTS, Pose, Spawn};

fn roster(n: u32) -> Vec<Spawn> {
    (0..n)
        .map(|i| Spawn {
            id: 100 + i,
            pose: Pose::new(
                0.75 + (i % 15) as f64 * 1.6,
                0.75 + (i / 15) as f64 * 1.6,
                0.1 * i as f64,
            ),
        })
        .collect()
}

#[test]
fn holds_zero_to_150_robots() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    assert!(a.is_empty());
    a.step();
    for n in [0, 1, 30, 150] {
        a.rebuild(&roster(n)).expect("rebuild");
        assert_eq!(a.len(), n as usize);
        assert_eq!(a.summary().actuators.len(), n as usize * N_JOINTS);
        for _ in 0..3 {
            a.step();
        }
        if n > 0 {
            let p = a.pose(n as usize - 1).expect("pose");
            let want = roster(n)[n as usize - 1].pose;
            assert!((p.x - want.x).abs() < 0.01 && (p.y - want.y).abs() < 0.01);
        }
    }
}

#[test]
fn rebuild_keeps_ids_in_roster_order() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&roster(5)).expect("rebuild");
    let mut next = roster(5);
    next.remove(1); // a death
    next.push(Spawn {
        id: 7,
        pose: Pose::new(20.0, 20.0, 0.0),
    }); // a birth
    a.rebuild(&next).expect("rebuild");
    assert_eq!(a.ids(), &[100, 102, 103, 104, 7]);
    let p = a.pose(4).expect("pose");
    assert!((p.x - 20.0).abs() < 1e-9 && (p.y - 20.0).abs() < 1e-9);
    assert!(a.time() == 0.0);
}

#[test]
fn pushed_across_x_25_reappears_near_0_moving_the_same_way() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&[Spawn {
        id: 1,
        pose: Pose::new(24.9, 10.0, 0.0),
    }])
    .expect("rebuild");
    // Let it settle, then throw it along +x at 2 m/s (and up, so that floor
    // friction does not stop it before the seam).
    for _ in 0..50 {
        a.step();
    }
    let v = a.free_velocity_mut(0).expect("qvel");
    v[0] = 2.0;
    v[2] = 1.0;
    let mut crossed = false;
    let mut before = (a.pose(0).expect("pose").x, 2.0);
    for _ in 0..150 {
        a.step();
        let x = a.pose(0).expect("pose").x;
        let vx = a.free_velocity_mut(0).expect("qvel")[0];
        assert!((0.0..25.0).contains(&x), "x = {x} left the box");
        if x < 1.0 {
            // One step earlier it was just short of x = 25, moving +x at
            // about the same speed: only the position was shifted.
            assert!(before.0 > 24.9, "jumped from {}", before.0);
            assert!(x < 0.01, "x after wrap {x}");
            assert!(
                vx > 1.5 && (vx - before.1).abs() < 0.05,
                "vx {} -> {vx}",
                before.1
            );
            crossed = true;
            break;
        }
        before = (x, vx);
    }
    assert!(crossed, "never wrapped: x = {}", a.pose(0).expect("pose").x);
    let p = a.pose(0).expect("pose");
    assert!((p.y - 10.0).abs() < 0.05);
}

#[test]
fn wraps_on_every_side() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&[
        Spawn {
            id: 0,
            pose: Pose::new(0.02, 5.0, 0.0),
        },
        Spawn {
            id: 1,
            pose: Pose::new(5.0, 0.02, 0.0),
        },
        Spawn {
            id: 2,
            pose: Pose::new(5.0, 24.98, 0.0),
        },
    ])
    .expect("rebuild");
    for (i, axis, v) in [(0, 0, -2.0), (1, 1, -2.0), (2, 1, 2.0)] {
        let qvel = a.free_velocity_mut(i).expect("qvel");
        qvel[axis] = v;
        qvel[2] = 1.0;
    }
    for _ in 0..50 {
        a.step();
    }
    assert!(a.pose(0).expect("pose").x > 24.0);
    assert!(a.pose(1).expect("pose").y > 24.0);
    assert!(a.pose(2).expect("pose").y < 1.0);
}

#[test]
fn bad_input_is_an_error_not_a_crash() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    let e = a.rebuild(&roster(151)).unwrap_err();
    assert!(
        matches!(
            e,
            ArenaError::TooManyRobots {
                requested: 151,
                max: 150
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("at most 150"));

    for (pose, what) in [
        (Pose::new(f64::NAN, 1.0, 0.0), "finite"),
        (Pose::new(1.0, 1.0, f64::INFINITY), "finite"),
        (Pose::new(25.0, 1.0, 0.0), "[0, 25)"),
        (Pose::new(-0.1, 1.0, 0.0), "[0, 25)"),
    ] {
        let e = a.rebuild(&[Spawn { id: 3, pose }]).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
        assert!(e.to_string().contains("robot 3"), "{e}");
    }
    let dup = [Spawn {
        id: 4,
        pose: Pose::new(1.0, 1.0, 0.0),
    }; 2];
    assert!(matches!(a.rebuild(&dup), Err(ArenaError::DuplicateId(4))));

    a.rebuild(&roster(2)).expect("rebuild");
    let e = a.set_targets(0, &[0.0; 7]).unwrap_err();
    assert_eq!(e.to_string(), "joint targets: expected 8 values, got 7");
    assert!(a.set_all_targets(&[0.0; 15]).is_err());
    let mut nan = [0.0; 8];
    nan[3] = f64::NAN;
    assert!(matches!(
        a.set_targets(1, &nan),
        Err(ArenaError::NonFiniteTarget {
            robot: 1,
            joint: 3,
            ..
        })
    ));
    assert!(matches!(
        a.set_targets(2, &[0.0; 8]),
        Err(ArenaError::RobotIndex { index: 2, len: 2 })
    ));
    assert!(a.joint_angles(0, &mut [0.0; 9]).is_err());
    // The failed calls left the world usable.
    a.set_all_targets(&[0.1; 16]).expect("targets");
    a.step();
    assert_eq!(a.len(), 2);
}

#[test]
fn zero_robots_per_arena_config_is_rejected() {
    let e = Arena::new(ArenaConfig {
        max_robots: 0,
        ..ArenaConfig::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("max_robots"));
    let e = Arena::new(ArenaConfig {
        width: -1.0,
        ..ArenaConfig::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("width"));
}

#[test]
fn an_unstable_step_keeps_every_robot_where_it_stood() {
    // Regression: MuJoCo's automatic reset on a NaN velocity put the whole
    // world back at the spawn poses, silently, and wrote MUJOCO_LOG.TXT.
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&roster(3)).expect("rebuild");
    a.set_targets(1, &[0.5; N_JOINTS]).expect("targets");
    for _ in 0..200 {
        a.step();
    }
    assert_eq!(a.resets(), 0);
    let before: Vec<Pose> = (0..3).map(|i| a.pose(i).expect("pose")).collect();
    let t = a.time();
    let spawn = roster(3);
    // Robot 1 has walked off its spawn pose: a reset would be visible.
    assert!((before[1].x - spawn[1].pose.x).abs() + (before[1].y - spawn[1].pose.y).abs() > 1e-4);
    a.free_velocity_mut(0).expect("velocity")[0] = f64::NAN;
    a.step();
    assert_eq!(a.resets(), 1);
    assert!(
        (a.time() - t - arena::TIMESTEP).abs() < 1e-12,
        "time {} after {t}",
        a.time()
    );
    for (i, b) in before.iter().enumerate() {
        let p = a.pose(i).expect("pose");
        assert!(
            (p.x - b.x).abs() < 1e-9 && (p.y - b.y).abs() < 1e-9 && (p.yaw - b.yaw).abs() < 1e-9,
            "robot {i} moved from {b:?} to {p:?}"
        );
    }
    // The world goes on stepping normally, and MuJoCo wrote no log file.
    for _ in 0..10 {
        a.step();
    }
    assert_eq!(a.resets(), 1);
    assert!(!std::path::Path::new("MUJOCO_LOG.TXT").exists());
    a.rebuild(&roster(2)).expect("rebuild");
    assert_eq!(a.resets(), 0);
}

/// Targets that change every step and differ per robot and joint.
fn moving_targets(step: usize, robot: usize) -> [f64; N_JOINTS] {
    std::array::from_fn(|j| 0.8 * ((step as f64) * 0.02 + (robot * N_JOINTS + j) as f64).sin())
}

#[test]
fn a_step_split_around_its_targets_is_one_step_with_them_set_first() {
    // The window runner computes the first half of a step while the
    // step's targets are on their way (the DDS lockstep): the records must
    // be those of one mj_step with the targets set first, to the bit.
    let mut whole = Arena::new(ArenaConfig::default()).expect("arena");
    let mut split = Arena::new(ArenaConfig::default()).expect("arena");
    whole.rebuild(&roster(30)).expect("rebuild");
    split.rebuild(&roster(30)).expect("rebuild");
    for step in 0..400 {
        for i in 0..30 {
            whole
                .set_targets(i, &moving_targets(step, i))
                .expect("targets");
        }
        whole.step();
        let start: Vec<_> = (0..30).map(|i| split.state(i).expect("state")).collect();
        split.step_begin();
        // In between, the state is still the one the step starts from.
        for (i, s) in start.iter().enumerate() {
            assert_eq!(
                &split.state(i).expect("state"),
                s,
                "robot {i} at step {step}"
            );
        }
        for i in 0..30 {
            split
                .set_targets(i, &moving_targets(step, i))
                .expect("targets");
        }
        split.step_end();
        assert_eq!(split.time().to_bits(), whole.time().to_bits());
        let (w, s) = (whole.data(), split.data());
        assert!(
            w.qpos() == s.qpos() && w.qvel() == s.qvel(),
            "step {step}: the split step left another state"
        );
    }
    assert_eq!((whole.resets(), split.resets()), (0, 0));
    // The robots did walk: the comparison was not of a world at rest.
    let moved = (0..30).any(|i| {
        let (p, q) = (split.pose(i).expect("pose"), roster(30)[i].pose);
        (p.x - q.x).abs() + (p.y - q.y).abs() > 1e-3
    });
    assert!(moved);
}

#[test]
fn an_unstable_split_step_is_undone_with_the_targets_set_in_between() {
    let mut a = Arena::new(ArenaConfig::default()).expect("arena");
    a.rebuild(&roster(3)).expect("rebuild");
    for step in 0..100 {
        a.step_begin();
        a.set_targets(1, &moving_targets(step, 1)).expect("targets");
        a.step_end();
    }
    let before: Vec<Pose> = (0..3).map(|i| a.pose(i).expect("pose")).collect();
    let t = a.time();
    a.free_velocity_mut(0).expect("velocity")[0] = f64::NAN;
    a.step_begin();
    a.set_targets(2, &[0.25; N_JOINTS]).expect("targets");
    a.step_end();
    assert_eq!(a.resets(), 1);
    assert!((a.time() - t - arena::TIMESTEP).abs() < 1e-12);
    for (i, b) in before.iter().enumerate() {
        let p = a.pose(i).expect("pose");
        assert!(
            (p.x - b.x).abs() < 1e-9 && (p.y - b.y).abs() < 1e-9,
            "robot {i} moved from {b:?} to {p:?}"
        );
    }
    // The undone step kept the targets set between its halves.
    let ctrl = a.data().ctrl();
    assert_eq!(&ctrl[2 * N_JOINTS..3 * N_JOINTS], &[0.25; N_JOINTS]);
    assert_eq!(&ctrl[N_JOINTS..2 * N_JOINTS], &moving_targets(99, 1));
    // The next steps are normal ones.
    for _ in 0..10 {
        a.step_begin();
        a.step_end();
    }
    assert_eq!(a.resets(), 1);
}
