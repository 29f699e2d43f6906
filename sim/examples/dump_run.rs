//! Prints the default arena and a short reactive Khepera run as JSON (for eyeballing renders).
use evojit_sim::*;

fn main() {
    let seed = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut world = World::new(&ArenaConfig::default(), seed).unwrap();
    let id = world.add_robot_random(RobotSpec::khepera(), 0.01).unwrap();
    world.start_recording(RecordEvery::Seconds(0.3));
    for _ in 0..2000 {
        let ir = world.read_ir(id);
        let left: u32 = ir[0..3].iter().map(|&v| v as u32).sum();
        let right: u32 = ir[3..6].iter().map(|&v| v as u32).sum();
        let (l, r) = if left + right < 300 {
            (8, 8)
        } else if left > right {
            (6, -6)
        } else {
            (-6, 6)
        };
        world.control_step(id, l, r, khepera::CONTROL_PERIOD);
    }
    let outlines: Vec<Vec<[f64; 2]>> = world.bodies().map(|b| b.outline()).collect();
    let traj = world.stop_recording().unwrap();
    let out = serde_json_like(&world, &outlines, &traj);
    println!("{out}");
    eprintln!("collisions {} ({:.1}/min)", world.collisions(id), world.collisions_per_minute(id));
}

fn serde_json_like(world: &World, outlines: &[Vec<[f64; 2]>], t: &Trajectory) -> String {
    let walls: Vec<String> = world.walls().iter().map(|w| format!("{:?}", w.points)).collect();
    let bodies: Vec<String> = outlines.iter().map(|o| format!("{o:?}")).collect();
    let path: Vec<String> = t.robot_path(0).iter().map(|(x, y)| format!("[{x},{y}]")).collect();
    format!(
        "{{\"walls\":[{}],\"bodies\":[{}],\"path\":[{}]}}",
        walls.join(","),
        bodies.join(","),
        path.join(",")
    )
}
