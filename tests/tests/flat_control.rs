//! The flat control table (`engine::tree::flat`, the `auto` backend of the box-pushing GP
//! stage) against the reference control interpreter (`engine::tree::control`): the same
//! actions at the same nodes and the same step count, on random trees (from random bytes,
//! every shape the size and depth limits allow, both the box-pushing set with its head rule
//! and a set of sequences and branches of arity 1-3), in two kinds of random world: a
//! hashed sensor stream whose outcomes run past every branch's arity (the "larger outcome
//! runs the last argument" rule) and ends at a random step, and the GP's ideal box-pushing
//! simulator with random dimensions, cameras and starts.

use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::flat::FlatControl;
use evojit_engine::tree::{Limits, PrimitiveSet, Tree};
use evojit_jit::tree::diff::{HashedStream, mixed_control_set, tree_from_bytes};
use evojit_sim::boxpush::{IdealParams, IdealSim, Move, Scene, StartSpec};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The GP stage's ideal world (sensor 0 `if_box_ahead`, 1 `box_where`, 2 `goal_where`), as
/// `robots::boxpush::gp::IdealWorld` defines it, logging every (action, node).
struct Ideal {
    sim: IdealSim,
    idle_limit: usize,
    log: Vec<(usize, usize)>,
}

impl World for Ideal {
    fn sense(&self, sensor: usize) -> usize {
        match sensor {
            0 => usize::from(!self.sim.box_ahead()),
            1 => self.sim.box_coarse(),
            _ => self.sim.goal_coarse(),
        }
    }
    fn act(&mut self, action: usize, node: usize) {
        self.log.push((action, node));
        self.sim.act([Move::FORWARD, Move::TURN_LEFT, Move::TURN_RIGHT][action]);
    }
    fn done(&self) -> bool {
        self.sim.reached() || (self.idle_limit > 0 && self.sim.idle() >= self.idle_limit)
    }
}

fn trees(set: &PrimitiveSet, mut bytes: &[u8], n: usize) -> Vec<Tree> {
    let limits = Limits { max_size: 150, max_depth: 15 };
    let d = &mut bytes;
    (0..n).map(|_| tree_from_bytes(set, d, &limits)).collect()
}

/// A random ideal world: dimensions, moves and cameras within the validated ranges.
fn world(r: &[f64; 9]) -> IdealParams {
    let view = |fov: f64, centre: f64, memory: f64| {
        serde_json::json!({
            "fov_half_deg": 20.0 + 60.0 * fov,
            "center_half_deg": (2.0 + 30.0 * centre).min(19.0 + 60.0 * fov),
            "lost_memory": (memory * 6.0) as u32,
        })
    };
    let p: IdealParams = serde_json::from_value(serde_json::json!({
        "robot_radius": 0.08 + 0.15 * r[0],
        "box_radius": 0.04 + 0.1 * r[1],
        "goal_radius": 0.1 + 0.2 * r[2],
        "step": 0.03 + 0.15 * r[3],
        "turn_deg": 5.0 + 85.0 * r[4],
        "ahead_reach": 0.02 + 0.15 * r[5],
        "ahead_half_width": 0.02 + 0.1 * r[6],
        "box_view": view(r[7], r[8], r[0]),
        "goal_view": view(r[8], r[7], r[1]),
    }))
    .expect("an ideal world");
    p.validate("world").expect("valid ranges");
    p
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Both sets, hashed sensor streams: every trial takes the interpreter's actions.
    #[test]
    fn flat_matches_interpreter_on_sensor_streams(
        bytes in proptest::collection::vec(any::<u8>(), 0..1500),
        seed in any::<u64>(),
        steps in 0usize..200,
        stop in 0usize..150,
        boxpush in any::<bool>(),
    ) {
        let set = if boxpush { PrimitiveSet::box_pushing() } else { mixed_control_set() };
        for (k, t) in trees(&set, &bytes, 8).iter().enumerate() {
            let flat = FlatControl::new(t, &set).expect("a control tree");
            let mut a = HashedStream::new(seed ^ k as u64, stop);
            let mut b = HashedStream::new(seed ^ k as u64, stop);
            let na = control::run_trial(t, &set, &mut a, steps).expect("a control tree");
            let nb = flat.run_trial(&mut b, steps);
            prop_assert_eq!((na, &a.log), (nb, &b.log), "{}", t.to_sexpr(&set));
        }
    }

    /// The box-pushing set in random ideal worlds from random starts.
    #[test]
    fn flat_matches_interpreter_in_random_ideal_worlds(
        bytes in proptest::collection::vec(any::<u8>(), 0..1500),
        r in proptest::array::uniform9(0.0f64..1.0),
        seed in any::<u64>(),
        steps in 1usize..150,
        idle_limit in 0usize..40,
    ) {
        let set = PrimitiveSet::box_pushing();
        let p = world(&r);
        let spec = StartSpec { box_distance: [0.3, 1.5], robot_distance: [0.2, 1.0] };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let starts: Vec<Scene> = (0..4).map(|_| spec.draw(&mut rng)).collect();
        for t in trees(&set, &bytes, 6) {
            let flat = FlatControl::new(&t, &set).expect("a control tree");
            for s in &starts {
                let mut a = Ideal { sim: IdealSim::new(&p, *s), idle_limit, log: Vec::new() };
                let mut b = Ideal { sim: IdealSim::new(&p, *s), idle_limit, log: Vec::new() };
                let na = control::run_trial(&t, &set, &mut a, steps).expect("a control tree");
                let nb = flat.run_trial(&mut b, steps);
                prop_assert_eq!((na, &a.log), (nb, &b.log), "{}", t.to_sexpr(&set));
                prop_assert_eq!(a.sim.state(), b.sim.state());
            }
        }
    }
}
