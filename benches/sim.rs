//! Simulator throughput.
//!
//! * `sim/khepera_default_arena_100_periods`: one Khepera in the default (seed) arena, reading
//!   its 8 IR sensors and choosing new motor levels every 300 ms control period (30 substeps of
//!   10 ms); counted in robot-substeps.
//! * `sim_crowded/*`: a 3 m × 3 m arena with 100 obstacles (circles and boxes, a third glued to
//!   the floor) and 10 Kheperas, the case the broad phase and the wall BVH are for. `step` counts
//!   world substeps (all 10 robots driving, turning away when they touch something), `read_ir`
//!   counts single-robot 8-sensor reads.
//! * `sbot/*`: the s-bot simulator in the box-pushing set-up of the thesis' §4.2; control steps
//!   counted in substeps, and single-robot reads of all sensors.
//!
//! Run with `cargo bench -p evojit-benches --bench sim`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use evojit_sim::sbot::{Colour, SbotConfig, SbotSensors, SbotWorld};
use evojit_sim::{ArenaConfig, BodyConfig, RobotId, RobotSpec, ShapeConfig, World, khepera};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::hint::black_box;

const PERIODS: u64 = 100;

fn drive(world: &mut World, id: RobotId) {
    for _ in 0..PERIODS {
        let ir = world.read_ir(id);
        // A crude avoider so the robot visits walls, corners and obstacles (contact code runs).
        let left: u32 = ir[0..3].iter().map(|&v| v as u32).sum();
        let right: u32 = ir[3..6].iter().map(|&v| v as u32).sum();
        let (l, r) = if left + right < 600 {
            (8, 7)
        } else if left > right {
            (5, -5)
        } else {
            (-5, 5)
        };
        world.control_step(id, l, r, khepera::CONTROL_PERIOD);
    }
}

/// 3 m square, 100 obstacles on a jittered 10 × 10 grid, 10 robots at random free poses.
fn crowded_world() -> (World, Vec<RobotId>) {
    let mut arena = ArenaConfig::rectangle(3.0, 3.0);
    let mut rng = StdRng::seed_from_u64(7);
    for i in 0..100 {
        let (gx, gy) = ((i % 10) as f64, (i / 10) as f64);
        let x = 0.15 + gx * 0.3 + rng.random_range(-0.05..0.05);
        let y = 0.15 + gy * 0.3 + rng.random_range(-0.05..0.05);
        let shape = if i % 2 == 0 {
            ShapeConfig::Circle { radius: rng.random_range(0.02..0.04) }
        } else {
            ShapeConfig::Rect {
                width: rng.random_range(0.03..0.08),
                height: rng.random_range(0.03..0.08),
            }
        };
        arena.obstacles.push(BodyConfig {
            shape,
            position: [x, y],
            angle_deg: rng.random_range(0.0..90.0),
            mass: 0.05,
            floor_friction: 0.4,
            fixed: i % 3 == 0,
        });
    }
    let mut world = World::new(&arena, 3).expect("bench arena is valid");
    let ids = (0..10)
        .map(|_| world.add_robot_random(RobotSpec::khepera(), 0.01).expect("free pose"))
        .collect();
    (world, ids)
}

/// One control period of 30 substeps; robots that touch something spin, the others cruise.
fn crowded_period(world: &mut World, ids: &[RobotId], period: u64) {
    for (k, &id) in ids.iter().enumerate() {
        let (l, r) = if world.in_contact(id) {
            if (k as u64 + period).is_multiple_of(2) { (-6, 6) } else { (6, -6) }
        } else {
            (8, 6 + ((k as u64 + period) % 3) as i8)
        };
        world.set_motors(id, l, r);
    }
    world.advance(khepera::CONTROL_PERIOD);
}

fn bench_sim(c: &mut Criterion) {
    let mut world = World::new(&ArenaConfig::default(), 1).expect("default arena is valid");
    let id = world.add_robot_random(RobotSpec::khepera(), 0.01).expect("free pose");
    let steps_per_period = (khepera::CONTROL_PERIOD / world.time_step()).round() as u64;
    let mut group = c.benchmark_group("sim");
    group.throughput(Throughput::Elements(PERIODS * steps_per_period));
    group.bench_function("khepera_default_arena_100_periods", |b| {
        b.iter(|| {
            let mut w = world.clone();
            drive(&mut w, id);
            black_box(w.robot(id).pose())
        })
    });
    // IR reads alone, to separate sensing cost from physics.
    group.throughput(Throughput::Elements(1));
    group.bench_function("read_ir", |b| b.iter(|| black_box(world.read_ir(id))));
    group.finish();

    let (mut crowded, ids) = crowded_world();
    // Warm up so robots are spread out and some are pressed against obstacles.
    for p in 0..20 {
        crowded_period(&mut crowded, &ids, p);
    }
    let mut group = c.benchmark_group("sim_crowded");
    const CROWDED_PERIODS: u64 = 10;
    group.throughput(Throughput::Elements(CROWDED_PERIODS * steps_per_period));
    group.bench_function("step", |b| {
        b.iter(|| {
            let mut w = crowded.clone();
            for p in 0..CROWDED_PERIODS {
                crowded_period(&mut w, &ids, p);
            }
            black_box(w.robot(ids[0]).pose())
        })
    });
    group.throughput(Throughput::Elements(ids.len() as u64));
    group.bench_function("read_ir", |b| {
        b.iter(|| {
            for &id in &ids {
                black_box(crowded.read_ir(id));
            }
        })
    });
    group.finish();
}

/// The box-pushing set-up of §4.2 (Table 4): two s-bots with lit LEDs, a light-box, one arena
/// light; each 100 ms control step reads every sensor and sets the wheels, then runs 10
/// substeps. Counted in substeps.
fn bench_sbot(c: &mut Criterion) {
    let cfg = SbotConfig {
        num_robots: 2,
        num_lightboxes: 1,
        lightbox_mass: 0.035,
        arena_num_lights: 1,
        robot_has_light: true,
        camera_num_sectors: 8,
        camera_visible_colour: vec![Colour::Green, Colour::Yellow],
        ..SbotConfig::default()
    };
    let mut world = SbotWorld::new(&cfg, 1).expect("bench config is valid");
    let ids: Vec<RobotId> = world.robot_ids().collect();
    for &id in &ids {
        world.set_led(id, true);
    }
    const STEPS: u64 = 50;
    let mut group = c.benchmark_group("sbot");
    group.throughput(Throughput::Elements(STEPS * 10));
    group.bench_function("two_robots_lightbox_control_steps", |b| {
        let mut sensors = SbotSensors::default();
        b.iter(|| {
            let mut w = world.clone();
            for _ in 0..STEPS {
                for &id in &ids {
                    w.read_sensors_into(id, &mut sensors);
                    let front = sensors.ir[0] + sensors.ir[1] + sensors.ir[14];
                    w.set_wheels(id, 0.9, if front > 0.3 { 0.2 } else { 0.85 });
                }
                w.step(0.1);
            }
            black_box(w.robot_pose(ids[0]))
        })
    });
    group.throughput(Throughput::Elements(1));
    group.bench_function("read_sensors", |b| {
        let mut sensors = SbotSensors::default();
        b.iter(|| {
            world.read_sensors_into(ids[0], &mut sensors);
            black_box(sensors.ir[0])
        })
    });
    group.finish();
}

criterion_group!(benches, bench_sim, bench_sbot);
criterion_main!(benches);
