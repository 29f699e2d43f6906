//! The strategy classifier and the emergence measure on synthetic and simulated trajectories.

use evojit_robots::khepera::emergence::time_to_avoidance;
use evojit_robots::khepera::strategy::{Strategy, classify};
use evojit_robots::khepera::track::Sample;
use evojit_sim::{ArenaConfig, Pose, RobotSpec, World, khepera};

const DT: f64 = 0.3;

fn sample(t: f64, x: f64, y: f64, theta: f64, m: [i8; 2], ir: [u16; 8], collisions: u64) -> Sample {
    Sample { t, x, y, theta, m, ir, contact: false, collisions }
}

/// Integrates commanded levels on an open floor (no walls): the motion a controller asks for.
fn kinematic(cmds: impl Fn(usize, &Sample) -> ([i8; 2], [u16; 8]), n: usize) -> Vec<Sample> {
    let mut s = vec![sample(0.0, 0.45, 0.35, 0.0, [0, 0], [0; 8], 0)];
    for k in 0..n {
        let prev = s.last().unwrap().clone();
        let (m, ir) = cmds(k, &prev);
        let (l, r) = (m[0] as f64 * 0.008, m[1] as f64 * 0.008);
        let v = (l + r) / 2.0;
        let w = (r - l) / khepera::AXLE;
        let theta = prev.theta + w * DT;
        s.push(sample(
            prev.t + DT,
            prev.x + v * DT * prev.theta.cos(),
            prev.y + v * DT * prev.theta.sin(),
            theta,
            m,
            ir,
            0,
        ));
    }
    s
}

#[test]
fn spinning_in_place_is_spinning() {
    let s = kinematic(|_, _| ([5, -5], [0; 8]), 200);
    assert_eq!(classify(&s).0, Strategy::Spinning, "{:?}", classify(&s).1);
}

#[test]
fn straight_into_a_wall_is_straight_and_fast() {
    // The real simulator: full speed ahead until the wall stops the robot.
    let mut world = World::new(&ArenaConfig::rectangle(0.9, 0.7), 1).unwrap();
    let id = world.add_robot(RobotSpec::khepera().noiseless(), Pose::new(0.3, 0.35, 0.0)).unwrap();
    let mut s = Vec::new();
    for _ in 0..200 {
        world.control_step(id, 8, 8, khepera::CONTROL_PERIOD);
        let ir = world.read_ir(id);
        s.push(Sample::of(&world, id, (8, 8), ir));
    }
    let (strategy, m) = classify(&s);
    assert_eq!(strategy, Strategy::StraightAndFast, "{m:?}");
    assert!(m.contact > 0.5, "{m:?}");
}

#[test]
fn backing_away_is_backing_up() {
    // Forward in the open; when something is ahead, back off for a while.
    let s = kinematic(
        |k, _| {
            if k % 10 < 5 { ([6, 6], [0; 8]) } else { ([-6, -4], [0, 0, 600, 600, 0, 0, 0, 0]) }
        },
        200,
    );
    assert_eq!(classify(&s).0, Strategy::BackingUp, "{:?}", classify(&s).1);
}

#[test]
fn circling_in_free_space_is_dancing() {
    let s = kinematic(|_, _| ([8, 3], [0; 8]), 200);
    assert_eq!(classify(&s).0, Strategy::Dancing, "{:?}", classify(&s).1);
}

#[test]
fn straight_runs_with_turns_on_the_spot_are_perfect() {
    // 20 periods straight and fast, then an obstacle ahead: 5 periods of on-the-spot turning.
    let s = kinematic(
        |k, _| {
            if k % 25 < 20 { ([8, 8], [0; 8]) } else { ([7, -7], [0, 300, 500, 500, 300, 0, 0, 0]) }
        },
        200,
    );
    assert_eq!(classify(&s).0, Strategy::Perfect, "{:?}", classify(&s).1);
}

#[test]
fn gradual_turns_near_obstacles_are_bouncing() {
    let s = kinematic(
        |k, _| {
            if k % 25 < 20 { ([8, 8], [0; 8]) } else { ([8, 4], [0, 300, 400, 300, 0, 0, 0, 0]) }
        },
        200,
    );
    assert_eq!(classify(&s).0, Strategy::Bouncing, "{:?}", classify(&s).1);
}

#[test]
fn emergence_needs_a_collision_free_minute_at_speed() {
    let mut s = kinematic(|_, _| ([8, 8], [0; 8]), 420);
    // Collisions every 10 s during the first minute.
    for x in s.iter_mut() {
        x.collisions = (x.t.min(60.0) / 10.0) as u64;
    }
    let t = time_to_avoidance(&s, 60.0, 0.3, 0.0).expect("emerges");
    assert!((59.0..=61.0).contains(&t), "{t}");
    let spin = kinematic(|_, _| ([5, -5], [0; 8]), 400);
    assert_eq!(
        time_to_avoidance(&spin, 60.0, 0.3, 0.0),
        None,
        "spinning in place is not avoidance"
    );
    let short = kinematic(|_, _| ([8, 8], [0; 8]), 100);
    assert_eq!(time_to_avoidance(&short, 60.0, 0.3, 0.0), None, "a 30 s track has no full window");
}

#[test]
fn emergence_is_looked_for_after_childhood_only() {
    // Collision-free at full speed throughout: the first window starts where looking starts.
    let s = kinematic(|_, _| ([8, 8], [0; 8]), 420);
    let t = time_to_avoidance(&s, 60.0, 0.3, 20.0).expect("emerges");
    assert!((20.0..20.4).contains(&t), "{t}");
    // Still in childhood at the end of the track: nothing counts.
    assert_eq!(time_to_avoidance(&s, 60.0, 0.3, f64::INFINITY), None);
    // The track ends at 126 s: a childhood ending at 80 s leaves no full minute, one
    // ending at 65 s leaves one.
    assert_eq!(time_to_avoidance(&s, 60.0, 0.3, 80.0), None);
    assert!(time_to_avoidance(&s, 60.0, 0.3, 65.0).is_some());
}
