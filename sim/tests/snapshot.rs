//! World snapshots: a restored world continues exactly as the original.

use evojit_sim::{ArenaConfig, RobotSpec, World, WorldState, khepera};

fn drive(world: &mut World, periods: usize, salt: usize) -> Vec<[u16; 8]> {
    let id = evojit_sim::RobotId(0);
    (0..periods)
        .map(|k| {
            let ir = world.read_ir(id);
            // Deterministic pseudo-random actions that hit walls and push obstacles.
            let a = (k * 37 + salt * 11 + ir[2] as usize) % khepera::NUM_ACTIONS;
            let (l, r) = khepera::action_to_levels(a).unwrap();
            let (l, r) = if k % 3 == 0 { (8, 8) } else { (l, r) };
            world.control_step(id, l, r, khepera::CONTROL_PERIOD);
            ir
        })
        .collect()
}

#[test]
fn restored_world_continues_identically() {
    let arena = ArenaConfig::default();
    for seed in [1, 2, 3] {
        let mut a = World::new(&arena, seed).unwrap();
        a.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
        drive(&mut a, 200, 0);
        let snap = a.snapshot();
        let mut b = World::restore(&arena, &snap).unwrap();
        assert_eq!(b.snapshot(), snap);
        let ra = drive(&mut a, 300, 1);
        let rb = drive(&mut b, 300, 1);
        assert_eq!(ra, rb, "seed {seed}: sensor readings diverged");
        assert_eq!(a.snapshot(), b.snapshot(), "seed {seed}: states diverged");
        assert_eq!(a.time(), b.time());
    }
}

#[test]
fn snapshot_is_plain_data() {
    let arena = ArenaConfig::default();
    let mut a = World::new(&arena, 7).unwrap();
    a.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
    drive(&mut a, 50, 2);
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let back: WorldState = serde_json::from_str(&json).unwrap();
    assert_eq!(back.steps, snap.steps);
    assert_eq!(back.rng, snap.rng);
    assert_eq!(back.robots[0].collisions, snap.robots[0].collisions);
    assert_eq!(back.robots[0].touching, snap.robots[0].touching);
}

#[test]
fn restore_rejects_a_mismatched_arena() {
    let mut a = World::new(&ArenaConfig::default(), 1).unwrap();
    a.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
    let snap = a.snapshot();
    let err = World::restore(&ArenaConfig::rectangle(1.0, 1.0), &snap).unwrap_err();
    assert!(err.to_string().contains("snapshot.bodies"), "{err}");
}
