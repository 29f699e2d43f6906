//! Simulator throughput: one Khepera in the default (seed) arena, reading its 8 IR sensors and
//! choosing new motor levels every 300 ms control period (30 substeps of 10 ms).
//! Throughput is counted in robot-substeps.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use evojit_sim::{ArenaConfig, RobotSpec, World, khepera};
use std::hint::black_box;

const PERIODS: u64 = 100;

fn drive(world: &mut World, id: evojit_sim::RobotId) {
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
}

criterion_group!(benches, bench_sim);
criterion_main!(benches);
