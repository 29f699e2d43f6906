//! The broad phases must not change any result: ray casts and contact lists are compared with
//! exhaustive scans over every segment, body and robot, in a crowded arena while robots drive
//! into obstacles and push them.

use crate::arena::{ArenaConfig, BodyConfig, ShapeConfig};
use crate::contact::{robot_body, robot_seg};
use crate::geometry::{DVec2, Pose, v32};
use crate::ids::{RobotId, Target};
use crate::robot::RobotSpec;
use crate::world::World;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Ball;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// `n_obstacles` bodies, 8 robots, and a pillar of `pillar` segments; with 40 and 48 both
/// broad phases use their trees, with 6 and 8 their linear paths.
fn crowded(seed: u64, n_obstacles: usize, pillar: usize) -> (World, Vec<RobotId>) {
    let mut arena = ArenaConfig::rectangle(1.2, 1.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    for i in 0..n_obstacles {
        let shape = match i % 3 {
            0 => ShapeConfig::Circle { radius: rng.random_range(0.01..0.04) },
            1 => ShapeConfig::Rect {
                width: rng.random_range(0.01..0.08),
                height: rng.random_range(0.01..0.08),
            },
            _ => ShapeConfig::Polygon { points: vec![[0.0, 0.0], [0.05, 0.0], [0.01, 0.04]] },
        };
        arena.obstacles.push(BodyConfig {
            shape,
            position: [rng.random_range(0.05..1.15), rng.random_range(0.05..0.95)],
            angle_deg: rng.random_range(0.0..360.0),
            mass: rng.random_range(0.005..0.1),
            floor_friction: 0.3,
            fixed: i % 5 == 0,
        });
    }
    // A pillar of many short segments, so walls need the BVH too.
    let pillar: Vec<[f64; 2]> = (0..pillar)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / pillar as f64;
            [0.6 + 0.08 * a.cos(), 0.5 + 0.08 * a.sin()]
        })
        .collect();
    arena.walls.push(crate::arena::WallConfig { points: pillar, closed: true, boundary: false });
    let mut world = World::new(&arena, seed).unwrap();
    let ids = (0..8)
        .map(|_| world.add_robot_random(RobotSpec::khepera().noiseless(), 0.0).unwrap())
        .collect();
    (world, ids)
}

fn cast_all(w: &World, origin: DVec2, dir: DVec2, max: f64, skip: Option<RobotId>) -> Option<f64> {
    let ray = Ray::new(v32(origin), v32(dir));
    let mut best = max as f32;
    let mut hit = false;
    for s in &w.walls.segs {
        if let Some(t) = s.seg.cast_local_ray(&ray, best, true) {
            best = t;
            hit = true;
        }
    }
    for b in &w.bodies {
        if let Some(t) = b.geom.shape().cast_ray(&b.pose.to_parry(), &ray, best, true) {
            best = t;
            hit = true;
        }
    }
    for (j, r) in w.robots.iter().enumerate() {
        if skip.map(|s| s.index()) == Some(j) {
            continue;
        }
        let ball = Ball::new(r.spec.radius as f32);
        if let Some(t) = ball.cast_ray(&r.pose.to_parry(), &ray, best, true) {
            best = t;
            hit = true;
        }
    }
    hit.then_some(best as f64)
}

/// (target, segment, gap) of every contact of robot `ri`, found by scanning everything.
fn contacts_all(w: &World, ri: usize) -> Vec<(Target, u32, f64)> {
    let mut out = Vec::new();
    let c = w.robots[ri].pose.position();
    let rad = w.robots[ri].spec.radius;
    let reach = rad + w.margin;
    for (si, s) in w.walls.segs.iter().enumerate() {
        if s.near(c, reach) {
            let (_, d) = robot_seg(c, rad, s);
            if d <= w.margin {
                out.push((Target::Wall(s.wall), si as u32, d));
            }
        }
    }
    for (bi, b) in w.bodies.iter().enumerate() {
        if b.pose.position().distance(c) <= reach + b.bound_r {
            let (_, d) = robot_body(c, rad, b);
            if d <= w.margin {
                out.push((Target::Body(bi as u32), 0, d));
            }
        }
    }
    for (rj, o) in w.robots.iter().enumerate() {
        let d = o.pose.position().distance(c) - rad - o.spec.radius;
        if rj != ri && d <= w.margin {
            out.push((Target::Robot(rj as u32), 0, d));
        }
    }
    out
}

#[test]
fn ray_casts_match_an_exhaustive_scan() {
    ray_casts_match(40, 48);
    ray_casts_match(6, 8);
}

fn ray_casts_match(n_obstacles: usize, pillar: usize) {
    let (mut world, ids) = crowded(3, n_obstacles, pillar);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut hits = 0;
    for round in 0..20 {
        for &id in &ids {
            world.set_motors(id, 8, (round % 5) as i8);
        }
        world.advance(0.3);
        for _ in 0..500 {
            let o = DVec2::new(rng.random_range(-0.1..1.3), rng.random_range(-0.1..1.1));
            // Axis-aligned directions included: they meet zero-width segment boxes edge-on.
            let a = if rng.random_bool(0.2) {
                rng.random_range(0..4) as f64 * std::f64::consts::FRAC_PI_2
            } else {
                rng.random_range(-3.2..3.2)
            };
            let dir = DVec2::new(a.cos(), a.sin());
            let max = rng.random_range(0.001..1.5);
            let skip = rng.random_bool(0.5).then(|| ids[rng.random_range(0..ids.len())]);
            let fast = world.cast_ray(o, dir, max, skip);
            assert_eq!(fast, cast_all(&world, o, dir, max, skip), "ray from {o:?} at {a}");
            hits += fast.is_some() as u32;
        }
        // IR rays start on the rim; compare each robot's noise-free readings too.
        for &id in &ids {
            let r = &world.robots[id.index()];
            let (c, th) = (r.pose.position(), r.pose.theta);
            let model = r.spec.ir_model.clone();
            let wsum: f64 = model.ray_weights.iter().sum();
            let expect: Vec<f64> = r
                .ir_geom
                .iter()
                .map(|(o, dirs)| {
                    let origin = c + crate::geometry::rotate(DVec2::new(o[0], o[1]), th);
                    let mut acc = 0.0;
                    for (k, d) in dirs.iter().enumerate() {
                        let d = crate::geometry::rotate(DVec2::new(d[0], d[1]), th);
                        let t = cast_all(&world, origin, d, model.max_range, Some(id));
                        acc += model.ray_weights[k] * model.response(t);
                    }
                    acc / wsum
                })
                .collect();
            assert_eq!(world.ir_expected(id), expect);
        }
    }
    assert!(hits > 1000, "the test should mostly hit things: {hits}");
}

#[test]
fn contact_lists_match_an_exhaustive_scan_while_pushing() {
    contacts_match(40, 48);
    contacts_match(6, 8);
}

fn contacts_match(n_obstacles: usize, pillar: usize) {
    let (mut world, ids) = crowded(5, n_obstacles, pillar);
    let mut touched = 0;
    for step in 0..1500 {
        if step % 30 == 0 {
            for (k, &id) in ids.iter().enumerate() {
                let turn = ((step / 30 + k) % 7) as i8;
                world.set_motors(id, 8, 8 - turn);
            }
        }
        world.step();
        for ri in 0..ids.len() {
            let (a, z) = world.robots[ri].contacts;
            let fast: Vec<_> = world.contacts[a as usize..z as usize]
                .iter()
                .map(|c| (c.target, c.seg, c.dist))
                .collect();
            touched += fast.iter().filter(|c| c.2 <= 0.0003).count();
            assert_eq!(fast, contacts_all(&world, ri), "robot {ri} at step {step}");
        }
        assert!(world.broad.valid());
    }
    assert!(touched > 100, "robots should touch things: {touched}");
    // Teleporting keeps the broad phase usable for the next query.
    world.set_robot_pose(ids[0], Pose::new(0.3, 0.2, 1.0));
    assert!(world.broad.valid());
}
