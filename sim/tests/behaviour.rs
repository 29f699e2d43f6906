//! Behavioural tests of the world: sensors, contacts, pushing, determinism, placement.

use evojit_sim::*;

const R: f64 = khepera::RADIUS;

fn rect_world(w: f64, h: f64) -> World {
    World::new(&ArenaConfig::rectangle(w, h), 1).unwrap()
}

fn quiet() -> RobotSpec {
    RobotSpec::khepera().noiseless()
}

/// A movable, axis-aligned rectangular box of `size` (width, height) at `position`.
fn loose_box(size: [f64; 2], position: [f64; 2], mass: f64, floor_friction: f64) -> BodyConfig {
    BodyConfig {
        shape: ShapeConfig::Rect { width: size[0], height: size[1] },
        position,
        angle_deg: 0.0,
        mass,
        floor_friction,
        fixed: false,
    }
}

#[test]
fn ir_response_falls_with_distance_and_is_zero_facing_away() {
    let mut world = rect_world(1.0, 1.0);
    let id = world.add_robot(quiet(), Pose::new(0.5, 0.5, 0.0)).unwrap();
    let front = |world: &mut World, gap: f64| {
        world.set_robot_pose(id, Pose::new(1.0 - R - gap, 0.5, 0.0));
        let ir = world.read_ir(id);
        (ir[2] as f64 + ir[3] as f64) / 2.0
    };
    let r1 = front(&mut world, 0.01);
    let r3 = front(&mut world, 0.03);
    let r5 = front(&mut world, 0.05);
    assert!(r1 > r3 && r3 > r5, "1cm {r1}, 3cm {r3}, 5cm {r5}");
    assert!(r1 > 500.0, "1 cm should read high: {r1}");
    assert!(r5 < 80.0, "5 cm should read low: {r5}");
    // Facing away from the wall at 1 cm: the front sensors see nothing, the rear ones see it.
    world.set_robot_pose(id, Pose::new(1.0 - R - 0.01, 0.5, std::f64::consts::PI));
    let ir = world.read_ir(id);
    assert_eq!(&ir[0..6], &[0; 6]);
    assert!(ir[6] > 300 && ir[7] > 300, "{ir:?}");
    // Side sensor 0 (left, +90°) sees a wall on the left only.
    world.set_robot_pose(id, Pose::new(0.5, 1.0 - R - 0.01, 0.0));
    let ir = world.read_ir(id);
    assert!(ir[0] > 500 && ir[5] == 0, "{ir:?}");
}

#[test]
fn ir_noise_is_applied_and_clamped() {
    let mut world = rect_world(1.0, 1.0);
    let id = world.add_robot(RobotSpec::khepera(), Pose::new(1.0 - R - 0.02, 0.5, 0.0)).unwrap();
    let expected = world.ir_expected(id)[2];
    let n = 2000;
    let (mut sum, mut sq) = (0.0, 0.0);
    for _ in 0..n {
        let v = world.read_ir(id)[2] as f64 - expected;
        sum += v;
        sq += v * v;
    }
    let mean = sum / n as f64;
    let sd = (sq / n as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 3.0 && (sd - 20.0).abs() < 3.0, "mean {mean} sd {sd}");
    // Far from everything the noise is clamped at 0, never wraps.
    world.set_robot_pose(id, Pose::new(0.5, 0.5, 0.0));
    for _ in 0..100 {
        assert!(world.read_ir(id).iter().all(|&v| v < 120));
    }
}

#[test]
fn driving_into_wall_stops_without_penetration_and_counts_once() {
    let mut world = rect_world(1.0, 1.0);
    let id = world.add_robot(quiet(), Pose::new(0.5, 0.5, 0.0)).unwrap();
    world.set_motors(id, 8, 8);
    let mut first_contact = None;
    for step in 0..2000 {
        world.step();
        let x = world.robot(id).pose().x;
        assert!(x + R <= 1.0 + 1e-5, "penetrated by {} at step {step}", x + R - 1.0);
        if first_contact.is_none() && world.in_contact(id) {
            first_contact = Some(step);
        }
    }
    let p = world.robot(id).pose();
    assert!((p.x - (1.0 - R)).abs() < 1e-4, "should rest at the wall: {p:?}");
    assert!((p.y - 0.5).abs() < 1e-6 && p.theta.abs() < 1e-9, "head-on push must not slide: {p:?}");
    // 0.4725 m at 64 mm/s ≈ 7.4 s.
    let t = first_contact.unwrap() as f64 * world.time_step();
    assert!((t - 0.4725 / 0.064).abs() < 0.05, "contact at {t}");
    assert_eq!(world.collisions(id), 1);
    assert!(world.in_contact(id));
    assert_eq!(world.touching(id), vec![ContactTarget::Wall(0)]);
    // Back off and hit it again: a second onset.
    world.control_step(id, -7, -7, 1.0);
    assert!(!world.in_contact(id));
    world.control_step(id, 8, 8, 2.0);
    assert_eq!(world.collisions(id), 2);
    assert!(world.collisions_per_minute(id) > 0.0);
}

fn slide_along_wall(wall_friction: f64) -> (f64, World, RobotId) {
    let mut arena = ArenaConfig::rectangle(1.0, 1.0);
    arena.physics.wall_friction = wall_friction;
    let mut world = World::new(&arena, 1).unwrap();
    // 30° off the wall normal, heading up-right into the right wall.
    let id = world.add_robot(quiet(), Pose::new(0.8, 0.3, 30f64.to_radians())).unwrap();
    world.set_motors(id, 6, 6);
    while !world.in_contact(id) {
        world.step();
        assert!(world.time() < 10.0);
    }
    let at_contact = world.robot(id).pose();
    world.advance(2.0);
    let p = world.robot(id).pose();
    assert!((p.x - (1.0 - R)).abs() < 1e-3, "stays on the wall: {p:?}");
    (p.y - at_contact.y, world, id)
}

#[test]
fn oblique_wall_contact_slides_tangentially() {
    // Free speed 48 mm/s; its tangential share is sin30° · 48 = 24 mm/s.
    let (frictionless, _, _) = slide_along_wall(0.0);
    assert!((frictionless - 0.048).abs() < 2e-3, "frictionless wall: slid {frictionless} m in 2 s");
    let (slid, mut world, id) = slide_along_wall(0.6);
    // Wall friction slows the slide and rolls the robot towards facing the wall.
    assert!(slid > 0.01 && slid < frictionless - 0.01, "slid {slid} m in 2 s");
    assert_eq!(world.collisions(id), 1, "grinding along a wall is one collision");
    // Turning while pressed against the wall is hard: heading changes less than in free space.
    let th0 = world.robot(id).pose().theta;
    world.control_step(id, 8, 6, 1.0);
    let turned = wrap_angle(world.robot(id).pose().theta - th0).abs();
    let free = (2.0 * 0.008 / khepera::AXLE) * 1.0;
    assert!(turned < 0.5 * free, "turned {turned} rad, free turning would be {free}");
}

fn push_box(mass: f64) -> (f64, f64) {
    let mut arena = ArenaConfig::rectangle(2.0, 1.0);
    arena.boxes.push(loose_box([0.05, 0.05], [0.5, 0.5], mass, 0.4));
    let mut world = World::new(&arena, 3).unwrap();
    let id = world.add_robot(quiet(), Pose::new(0.5 - 0.025 - R - 0.01, 0.5, 0.0)).unwrap();
    let x0 = world.robot(id).pose().x;
    world.control_step(id, 8, 8, 5.0);
    let b = world.body_pose(BodyKind::Box, 0).unwrap();
    let robot_dx = world.robot(id).pose().x - x0;
    // The box must never overlap the robot.
    assert!(b.x - 0.025 >= world.robot(id).pose().x + R - 1e-4);
    (b.x - 0.5, robot_dx)
}

#[test]
fn pushing_boxes_depends_on_mass() {
    let (light_box, light_robot) = push_box(0.02);
    let (mid_box, mid_robot) = push_box(0.04);
    let (heavy_box, heavy_robot) = push_box(0.2);
    assert!(light_box > 0.1, "light box moved {light_box}");
    assert!(mid_box > 0.03 && mid_box < light_box * 0.8, "mid {mid_box} vs light {light_box}");
    assert!(heavy_box.abs() < 1e-3, "too heavy to push, moved {heavy_box}");
    assert!(
        light_robot > mid_robot && mid_robot > heavy_robot,
        "{light_robot} {mid_robot} {heavy_robot}"
    );
    assert!(heavy_robot < 0.011, "robot stalls at the heavy box: {heavy_robot}");
}

#[test]
fn two_robots_cooperate_to_push_what_one_cannot() {
    let mut arena = ArenaConfig::rectangle(2.0, 1.0);
    arena.boxes.push(loose_box([0.05, 0.2], [0.5, 0.5], 0.09, 0.4));
    let run = |n: usize| {
        let mut world = World::new(&arena, 3).unwrap();
        let ys = [0.45, 0.55];
        let ids: Vec<_> = (0..n)
            .map(|k| world.add_robot(quiet(), Pose::new(0.44, ys[k], 0.0)).unwrap())
            .collect();
        for &id in &ids {
            world.set_motors(id, 8, 8);
        }
        world.advance(5.0);
        world.body_pose(BodyKind::Box, 0).unwrap().x - 0.5
    };
    assert!(run(1).abs() < 1e-3);
    assert!(run(2) > 0.05);
}

#[test]
fn spinning_in_place_rotates_at_axle_rate() {
    let mut world = rect_world(1.0, 1.0);
    let id = world.add_robot(quiet(), Pose::new(0.5, 0.5, 0.3)).unwrap();
    world.set_motors(id, 5, -5);
    let mut total = 0.0;
    let mut prev = world.robot(id).pose().theta;
    for _ in 0..200 {
        world.step();
        let th = world.robot(id).pose().theta;
        total += wrap_angle(th - prev);
        prev = th;
    }
    let p = world.robot(id).pose();
    assert!((p.x - 0.5).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9, "{p:?}");
    let expected = -(2.0 * 5.0 * 0.008 / khepera::AXLE) * 2.0; // clockwise, 2 s
    assert!((total - expected).abs() < 1e-6, "turned {total}, expected {expected}");
}

#[test]
fn driving_a_circle_follows_the_closed_form_and_returns_to_start() {
    // Constant wheel speeds 4 and 6 levels: v = 0.04 m/s, ω = 2·0.008/0.053 rad/s. The time step
    // is chosen so that 2000 substeps make exactly one revolution.
    let (v, w) = (5.0 * 0.008, 2.0 * 0.008 / khepera::AXLE);
    let n = 2000;
    let mut arena = ArenaConfig::rectangle(1.0, 1.0);
    arena.physics.time_step = std::f64::consts::TAU / w / n as f64;
    let mut world = World::new(&arena, 1).unwrap();
    let start = Pose::new(0.5, 0.4, 0.3);
    let id = world.add_robot(quiet(), start).unwrap();
    world.set_motors(id, 4, 6);
    let dt = world.time_step();
    let mut worst: f64 = 0.0;
    for k in 1..=n {
        world.step();
        let t = k as f64 * dt;
        let ex = start.x + v / w * ((start.theta + w * t).sin() - start.theta.sin());
        let ey = start.y - v / w * ((start.theta + w * t).cos() - start.theta.cos());
        let p = world.robot(id).pose();
        worst = worst.max((p.x - ex).abs()).max((p.y - ey).abs());
        assert!(wrap_angle(p.theta - (start.theta + w * t)).abs() < 1e-9, "heading at step {k}");
    }
    // Explicit Euler would end ~1 mm outside the circle after one revolution here; the arc is exact
    // up to rounding.
    assert!(worst < 1e-9, "off the circle by {worst} m");
    let p = world.robot(id).pose();
    assert!((p.x - start.x).abs() < 1e-9 && (p.y - start.y).abs() < 1e-9, "{p:?}");
    assert!(!world.in_contact(id) && world.collisions(id) == 0);
}

fn reactive_run(seed: u64, steps: usize) -> (Trajectory, u64) {
    let mut world = World::new(&ArenaConfig::default(), seed).unwrap();
    let id = world.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
    world.start_recording(RecordEvery::Steps(10));
    for _ in 0..steps {
        let ir = world.read_ir(id);
        let left: u32 = ir[0..3].iter().map(|&v| v as u32).sum();
        let right: u32 = ir[3..6].iter().map(|&v| v as u32).sum();
        let (l, r) = if left + right < 400 {
            (8, 8)
        } else if left > right {
            (6, -4)
        } else {
            (-4, 6)
        };
        world.control_step(id, l, r, khepera::CONTROL_PERIOD);
    }
    let c = world.collisions(id);
    (world.stop_recording().unwrap(), c)
}

#[test]
fn same_seed_same_trajectory_different_seed_differs() {
    let (a, ca) = reactive_run(11, 300);
    let (b, cb) = reactive_run(11, 300);
    assert_eq!(a, b);
    assert_eq!(ca, cb);
    let bits =
        |t: &Trajectory| t.frames.iter().map(|f| f.robots[0].pose.x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    let (c, _) = reactive_run(12, 300);
    assert_ne!(a, c);
    // Cloning mid-run gives an independent, identical continuation.
    let mut w = World::new(&ArenaConfig::default(), 5).unwrap();
    let id = w.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
    w.control_step(id, 8, 7, 3.0);
    let mut w2 = w.clone();
    for world in [&mut w, &mut w2] {
        for k in 0..50 {
            let ir = world.read_ir(id);
            world.control_step(id, (ir[2] % 16) as i8 - 7, (k % 16) as i8 - 7, 0.3);
        }
    }
    assert_eq!(w.robot(id).pose(), w2.robot(id).pose());
    assert_eq!(w.read_ir(id), w2.read_ir(id));
}

#[test]
fn noise_free_runs_are_seed_independent_with_fixed_start() {
    let run = |seed| {
        let mut world = World::new(&ArenaConfig::default(), seed).unwrap();
        let id = world.add_robot(quiet(), Pose::new(0.45, 0.15, 1.0)).unwrap();
        world.control_step(id, 8, 6, 10.0);
        world.robot(id).pose()
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn random_placement_never_overlaps() {
    let arena = ArenaConfig::default();
    let mut world = World::new(&arena, 99).unwrap();
    let outlines: Vec<Vec<[f64; 2]>> = world.bodies().map(|b| b.outline()).collect();
    let boundary = &arena.walls[0].points;
    for _ in 0..500 {
        let p = world.random_free_pose(R, 0.0).unwrap();
        let c = p.position();
        assert!(geometry::point_in_polygon(c, boundary), "outside the arena: {p:?}");
        let n = boundary.len();
        for i in 0..n {
            assert!(
                seg_dist(c, boundary[i], boundary[(i + 1) % n]) >= R - 1e-6,
                "overlaps a wall: {p:?}"
            );
        }
        for o in &outlines {
            assert!(!geometry::point_in_polygon(c, o));
            for i in 0..o.len() {
                // Circles are drawn as inscribed 24-gons; allow for the sagitta.
                assert!(
                    seg_dist(c, o[i], o[(i + 1) % o.len()]) >= R - 2e-4,
                    "overlaps an obstacle: {p:?}"
                );
            }
        }
    }
    // Placed robots do not move when idle (nothing to push them out of).
    let ids: Vec<_> = (0..5).map(|_| world.add_robot_random(quiet(), 0.005).unwrap()).collect();
    let before: Vec<_> = ids.iter().map(|&i| world.robot(i).pose()).collect();
    world.advance(1.0);
    for (k, &i) in ids.iter().enumerate() {
        assert_eq!(world.robot(i).pose(), before[k]);
        assert_eq!(world.collisions(i), 0);
    }
}

fn seg_dist(p: DVec2, a: [f64; 2], b: [f64; 2]) -> f64 {
    let (a, b) = (DVec2::new(a[0], a[1]), DVec2::new(b[0], b[1]));
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.dot(ab)).clamp(0.0, 1.0);
    (a + ab * t).distance(p)
}

#[test]
fn long_random_runs_never_leave_the_arena() {
    let arena = ArenaConfig::default();
    let mut world = World::new(&arena, 2024).unwrap();
    let ids: Vec<_> =
        (0..3).map(|_| world.add_robot_random(RobotSpec::khepera(), 0.01).unwrap()).collect();
    let boundary = arena.walls[0].points.clone();
    let mut k = 0u64;
    for _ in 0..400 {
        for &id in &ids {
            k = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            world.set_action(id, (k >> 33) as usize % khepera::NUM_ACTIONS);
        }
        world.advance(khepera::CONTROL_PERIOD);
        for &id in &ids {
            let c = world.robot(id).pose().position();
            assert!(geometry::point_in_polygon(c, &boundary));
            let n = boundary.len();
            for i in 0..n {
                assert!(seg_dist(c, boundary[i], boundary[(i + 1) % n]) >= R - 1e-4);
            }
        }
    }
    for b in world.bodies() {
        assert!(geometry::point_in_polygon(b.pose.position(), &boundary));
    }
}

#[test]
fn robots_do_not_pass_through_each_other() {
    let mut world = rect_world(1.0, 1.0);
    let a = world.add_robot(quiet(), Pose::new(0.3, 0.5, 0.0)).unwrap();
    let b = world.add_robot(quiet(), Pose::new(0.7, 0.5, std::f64::consts::PI)).unwrap();
    world.set_motors(a, 8, 8);
    world.set_motors(b, 8, 8);
    for _ in 0..1000 {
        world.step();
        let d = world.robot(a).pose().position().distance(world.robot(b).pose().position());
        assert!(d >= 2.0 * R - 1e-5, "overlap {d}");
    }
    assert_eq!(world.collisions(a), 1);
    assert_eq!(world.touching(a), vec![ContactTarget::Robot(b)]);
    // Each robot also senses the other.
    assert!(world.read_ir(a)[2] > 500);
}

#[test]
fn recorder_samples_at_requested_rate_and_serialises() {
    let mut world = rect_world(1.0, 1.0);
    let id = world.add_robot(quiet(), Pose::new(0.5, 0.5, 0.0)).unwrap();
    world.start_recording(RecordEvery::Seconds(0.3));
    for _ in 0..10 {
        world.read_ir(id);
        world.control_step(id, 3, 4, 0.3);
    }
    let traj = world.stop_recording().unwrap();
    assert_eq!(traj.every_steps, 30);
    assert_eq!(traj.frames.len(), 11);
    assert!((traj.frames[10].t - 3.0).abs() < 1e-9);
    assert_eq!(traj.frames[10].robots[0].motors, [3, 4]);
    assert_eq!(traj.robot_path(0).len(), 11);
    let json = serde_json::to_string(&traj).unwrap();
    let back: Trajectory = serde_json::from_str(&json).unwrap();
    assert_eq!(back.frames.len(), traj.frames.len());
    for (a, b) in back.frames.iter().zip(&traj.frames) {
        assert!((a.robots[0].pose.x - b.robots[0].pose.x).abs() < 1e-12);
        assert_eq!(a.robots[0].motors, b.robots[0].motors);
    }
    assert!(world.recording().is_none());
}

#[test]
fn recording_does_not_change_the_run() {
    let run = |record: bool| {
        let mut world = World::new(&ArenaConfig::default(), 8).unwrap();
        let id = world.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
        if record {
            world.start_recording(RecordEvery::Steps(1));
        }
        for _ in 0..100 {
            let ir = world.read_ir(id);
            world.control_step(id, if ir[2] > 200 { -5 } else { 8 }, 7, 0.3);
        }
        world.robot(id).pose()
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn lights_are_seen_unless_occluded() {
    let mut arena = ArenaConfig::rectangle(1.0, 1.0);
    arena.lights.push(LightConfig { position: [0.8, 0.5], intensity: 1.0 });
    arena.walls.push(WallConfig {
        points: vec![[0.5, 0.7], [0.5, 0.95]],
        closed: false,
        boundary: false,
    });
    let mut world = World::new(&arena, 1).unwrap();
    let id = world.add_robot(quiet(), Pose::new(0.6, 0.5, 0.0)).unwrap();
    let l = world.read_light(id);
    assert!(l[2] > 100.0 && l[2] > 10.0 * l[6].max(1.0), "{l:?}");
    // Behind the short wall: occluded.
    world.set_robot_pose(id, Pose::new(0.4, 0.85, 0.0));
    world.set_robot_pose(id, Pose::new(0.4, 0.8, -0.3));
    let to_light = world.cast_ray(
        DVec2::new(0.4, 0.8),
        (DVec2::new(0.8, 0.5) - DVec2::new(0.4, 0.8)).normalize(),
        1.0,
        Some(id),
    );
    assert!(to_light.is_some());
    assert!(world.read_light(id).iter().all(|&v| v == 0.0));
}

#[test]
fn geometry_accessors_describe_the_seed_arena() {
    let world = World::new(&ArenaConfig::default(), 0).unwrap();
    let b = world.bounds();
    assert!((0.85..1.0).contains(&b.width()) && (0.65..0.8).contains(&b.height()), "{b:?}");
    assert_eq!(world.bodies().count(), 3);
    assert!(world.bodies().all(|v| v.kind == BodyKind::Obstacle && v.outline().len() >= 4));
    // Four notches: each adds 4 vertices to the chamfered, kinked border (4·(6+1) = 28).
    assert_eq!(world.walls()[0].points.len(), 28);
}

#[test]
fn world_is_clone_and_send() {
    fn assert_send_clone<T: Send + Clone + 'static>() {}
    assert_send_clone::<World>();
    let world = World::new(&ArenaConfig::default(), 1).unwrap();
    let handle = std::thread::spawn(move || {
        let mut w = world;
        w.advance(1.0);
        w.time()
    });
    assert!((handle.join().unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn box_pinned_against_wall_stops_robot_without_overlap() {
    let mut arena = ArenaConfig::rectangle(1.0, 1.0);
    arena.boxes.push(loose_box([0.05, 0.05], [0.8, 0.5], 0.01, 0.3));
    let mut world = World::new(&arena, 1).unwrap();
    let id = world.add_robot(quiet(), Pose::new(0.7, 0.5, 0.0)).unwrap();
    world.control_step(id, 8, 8, 10.0);
    let b = world.body_pose(BodyKind::Box, 0).unwrap();
    let p = world.robot(id).pose();
    assert!(b.x + 0.025 <= 1.0 + 1e-5, "box in wall: {b:?}");
    assert!((b.x - 0.975).abs() < 1e-3, "box pushed to the wall: {b:?}");
    assert!(p.x + R <= b.x - 0.025 + 1e-5, "robot in box: {p:?} {b:?}");
    assert!(p.x + R > b.x - 0.025 - 1e-3, "robot still touching the box");
    assert_eq!(world.touching(id), vec![ContactTarget::Box(0)]);
}

#[test]
fn off_centre_push_rotates_the_box() {
    let mut arena = ArenaConfig::rectangle(2.0, 1.0);
    arena.boxes.push(loose_box([0.05, 0.15], [0.5, 0.5], 0.01, 0.3));
    let mut world = World::new(&arena, 1).unwrap();
    // Robot aims at the upper half of the long face.
    let id = world.add_robot(quiet(), Pose::new(0.44, 0.55, 0.0)).unwrap();
    world.control_step(id, 6, 6, 2.0);
    let b = world.body_pose(BodyKind::Box, 0).unwrap();
    assert!(b.x > 0.52, "{b:?}");
    assert!(b.theta < -0.05, "pushing above the centre turns the box clockwise: {b:?}");
}

#[test]
fn robot_fits_into_a_corner_notch_and_gets_stuck_there() {
    let arena = ArenaConfig::default();
    let pts = &arena.walls[0].points;
    let p = |i: usize| DVec2::new(pts[i][0], pts[i][1]);
    // First corner: pts[1], pts[4] are the notch mouth, pts[2], pts[3] its dead end.
    let mouth = (p(1) + p(4)) * 0.5;
    let end = (p(2) + p(3)) * 0.5;
    let u = (end - mouth).normalize();
    assert!((p(1).distance(p(4)) - 0.07).abs() < 1e-9, "notch is 7 cm wide");
    let start = mouth - u * 0.05;
    let mut world = World::new(&arena, 1).unwrap();
    let id = world.add_robot(quiet(), Pose::new(start.x, start.y, u.y.atan2(u.x))).unwrap();
    world.set_motors(id, 8, 8);
    for _ in 0..600 {
        world.step();
        let c = world.robot(id).pose().position();
        for i in 0..pts.len() {
            assert!(seg_dist(c, pts[i], pts[(i + 1) % pts.len()]) >= R - 1e-5);
        }
    }
    let c = world.robot(id).pose().position();
    assert!((c - end).dot(u).abs() < R + 1e-3, "reached the dead end: {c:?}");
    assert_eq!(world.collisions(id), 1);
    let ir = world.read_ir(id);
    assert!(ir[2] > 800 && ir[3] > 800, "dead end ahead: {ir:?}");
    assert!(ir[0] > 400 && ir[5] > 400, "notch walls on both sides: {ir:?}");
    // Backing out works (the trap is deceptive, not a prison).
    world.control_step(id, -7, -7, 3.0);
    assert!(!world.in_contact(id));
}

/// Obstacle avoidance is physically possible in the seed arena at the default speed (the
/// memory experiment's target behaviour is reachable): full speed ahead, and on the spot away
/// from the nearer side once the six front sensors sum to 150, drives 2 simulated minutes per
/// seed without a collision while mostly moving (`khepera_reactive` measures it on 10 seeds).
#[test]
fn reactive_avoider_never_collides_in_the_seed_arena() {
    for seed in 1..=5 {
        let mut world = World::new(&ArenaConfig::default(), seed).unwrap();
        let id = world.add_robot_random(RobotSpec::khepera(), 0.02).unwrap();
        let mut travelled = 0.0;
        for _ in 0..400 {
            let ir = world.read_ir(id);
            let left: u32 = ir[0..3].iter().map(|&v| v as u32).sum();
            let right: u32 = ir[3..6].iter().map(|&v| v as u32).sum();
            let (l, r) = match (left + right < 150, left > right) {
                (true, _) => (8, 8),
                (false, true) => (8, -7),
                (false, false) => (-7, 8),
            };
            let before = world.robot(id).pose();
            world.control_step(id, l, r, khepera::CONTROL_PERIOD);
            let after = world.robot(id).pose();
            travelled += ((after.x - before.x).powi(2) + (after.y - before.y).powi(2)).sqrt();
        }
        let collisions = world.collisions(id);
        assert_eq!(collisions, 0, "seed {seed}");
        // Top speed is 64 mm/s: 2 minutes at full speed ahead would be 7.7 m.
        assert!(travelled > 4.0, "seed {seed}: only {travelled:.2} m");
    }
}

#[test]
fn cast_rays_agrees_with_single_casts() {
    let mut world = World::new(&ArenaConfig::default(), 3).unwrap();
    let ids: Vec<RobotId> =
        (0..3).map(|_| world.add_robot_random(quiet(), 0.01).unwrap()).collect();
    let c = world.robot(ids[0]).pose().position();
    let rays: Vec<(DVec2, DVec2)> = (0..40)
        .map(|k| {
            let a = k as f64 * 0.37;
            (c + DVec2::new(0.03 * a.cos(), 0.03 * a.sin()), DVec2::new(a.cos(), a.sin()))
        })
        .collect();
    for max in [0.05, 0.3, 2.0] {
        let mut out = vec![None; rays.len()];
        world.cast_rays(&rays, max, Some(ids[0]), &mut out);
        for (k, &(o, d)) in rays.iter().enumerate() {
            assert_eq!(out[k], world.cast_ray(o, d, max, Some(ids[0])), "ray {k}, max {max}");
        }
        assert!(out.iter().any(|h| h.is_some()) || max < 0.1);
    }
}

#[test]
fn a_body_teleported_into_a_wall_is_pushed_out_on_the_next_step() {
    let mut arena = ArenaConfig::rectangle(1.0, 1.0);
    arena.boxes.push(loose_box([0.1, 0.1], [0.5, 0.5], 0.05, 0.4));
    let mut world = World::new(&arena, 1).unwrap();
    world.step();
    world.step();
    assert!(world.set_body_pose(BodyKind::Box, 0, Pose::new(0.98, 0.5, 0.0)));
    assert!(!world.set_body_pose(BodyKind::Box, 1, Pose::new(0.5, 0.5, 0.0)));
    assert!(!world.set_body_pose(BodyKind::Box, 0, Pose::new(f64::NAN, 0.5, 0.0)));
    world.step();
    let p = world.body_pose(BodyKind::Box, 0).unwrap();
    assert!((p.x - 0.95).abs() < 1e-4, "box should rest against the wall: {p:?}");
}
