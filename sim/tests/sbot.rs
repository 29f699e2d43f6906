//! The s-bot simulator: sensors respond as specified, robots push boxes and the floor's
//! friction slows them, actuators behave, runs are deterministic, bad configs are named.

use evojit_sim::sbot::{Colour, SbotConfig, SbotWorld};
use evojit_sim::{DVec2, Pose, RobotId};
use std::f64::consts::{FRAC_PI_2, PI};

fn quiet() -> SbotConfig {
    SbotConfig { sensor_noise: 0.0, ..SbotConfig::default() }
}

const ID: RobotId = RobotId(0);

#[test]
fn ir_falls_with_distance_and_reads_zero_beyond_range() {
    let cfg = SbotConfig { ir_position: vec![0, 4], ..quiet() };
    let mut w = SbotWorld::new(&cfg, 1).unwrap();
    let r = cfg.robot_radius;
    let mut last = f64::INFINITY;
    for gap in [0.002, 0.02, 0.04, 0.07] {
        w.set_robot_pose(ID, Pose::new(2.0 - r - gap, 1.0, 0.0));
        let s = w.read_sensors(ID);
        assert!(s.ir[0] < last && s.ir[0] > 0.0, "gap {gap}: {} after {last}", s.ir[0]);
        // Slot 4 looks out at 96°, away from the wall.
        assert_eq!(s.ir[1], 0.0);
        last = s.ir[0];
    }
    w.set_robot_pose(ID, Pose::new(2.0 - r - 0.12, 1.0, 0.0));
    assert_eq!(w.read_sensors(ID).ir[0], 0.0);
    // Facing the wall obliquely reads less than head-on at the same distance.
    w.set_robot_pose(ID, Pose::new(2.0 - r - 0.02, 1.0, 0.0));
    let head_on = w.read_sensors(ID).ir[0];
    w.set_robot_pose(ID, Pose::new(2.0 - r - 0.02, 1.0, 0.6));
    assert!(w.read_sensors(ID).ir[0] < head_on);
}

#[test]
fn ir_noise_stays_within_fifteen_percent() {
    let cfg = SbotConfig { ir_position: vec![0], ..SbotConfig::default() };
    let mut w = SbotWorld::new(&cfg, 2).unwrap();
    w.set_robot_pose(ID, Pose::new(2.0 - cfg.robot_radius - 0.03, 1.0, 0.0));
    let mut exact = SbotWorld::new(&SbotConfig { sensor_noise: 0.0, ..cfg.clone() }, 2).unwrap();
    exact.set_robot_pose(ID, Pose::new(2.0 - cfg.robot_radius - 0.03, 1.0, 0.0));
    let v0 = exact.read_sensors(ID).ir[0];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for _ in 0..500 {
        let v = w.read_sensors(ID).ir[0];
        lo = lo.min(v);
        hi = hi.max(v);
    }
    assert!(lo >= 0.85 * v0 - 1e-12 && hi <= 1.15 * v0 + 1e-12, "{lo} {hi} around {v0}");
    assert!(lo < 0.9 * v0 && hi > 1.1 * v0, "noise should span the band: {lo} {hi} around {v0}");
}

#[test]
fn camera_reports_the_sector_and_distance_of_a_light() {
    let cfg = SbotConfig {
        arena_num_lights: 1,
        arena_light_positions: vec![[1.0, 1.5]],
        camera_num_sectors: 4,
        camera_sector_offset: 0.5,
        camera_visible_colour: vec![Colour::White],
        ..quiet()
    };
    let mut w = SbotWorld::new(&cfg, 3).unwrap();
    let at = |w: &mut SbotWorld, theta: f64| {
        w.set_robot_pose(ID, Pose::new(1.0, 1.0, theta));
        w.read_sensors(ID).camera
    };
    // Light on the left (bearing 90°): sector 1 of 4 when sector 0 is centred on the heading.
    let c = at(&mut w, 0.0);
    assert!((c[1] - 0.5).abs() < 1e-12 && c[0] == 0.0 && c[2] == 0.0 && c[3] == 0.0, "{c:?}");
    assert!(at(&mut w, FRAC_PI_2)[0] > 0.0);
    assert!(at(&mut w, PI)[3] > 0.0);
    // Just past 45° to the left is sector 1 with offset 0.5 ...
    let c = at(&mut w, FRAC_PI_2 - PI / 4.0 - 1e-6);
    assert!(c[1] > 0.0, "{c:?}");
    // ... and inside sector 0 without offset.
    let mut w0 =
        SbotWorld::new(&SbotConfig { camera_sector_offset: 0.0, ..cfg.clone() }, 3).unwrap();
    assert!(at(&mut w0, FRAC_PI_2 - PI / 4.0)[0] > 0.0);
    // A colour the camera is not set to see is ignored.
    let mut g =
        SbotWorld::new(&SbotConfig { camera_visible_colour: vec![Colour::Green], ..cfg }, 3)
            .unwrap();
    assert!(at(&mut g, 0.0).iter().all(|&d| d == 0.0));
}

#[test]
fn camera_sees_leds_only_when_lit_and_proximity_camera_picks_the_closest() {
    let cfg = SbotConfig {
        num_robots: 3,
        robot_has_light: true,
        robot_light_colour: Colour::Yellow,
        camera_num_sectors: 8,
        camera_visible_colour: vec![Colour::Green, Colour::Yellow],
        proxi_camera_num_sectors: 4,
        proxi_camera_visible_colour: vec![Colour::Yellow],
        ..quiet()
    };
    let mut w = SbotWorld::new(&cfg, 4).unwrap();
    let (a, b, c) = (RobotId(0), RobotId(1), RobotId(2));
    w.set_robot_pose(a, Pose::new(0.5, 0.5, 0.0));
    w.set_robot_pose(b, Pose::new(1.0, 0.5, 0.0)); // 0.5 m ahead of a
    w.set_robot_pose(c, Pose::new(0.5, 1.5, 0.0)); // 1 m to a's left
    assert!(w.read_sensors(a).camera.iter().all(|&d| d == 0.0));
    assert_eq!(w.read_sensors(a).proxi_camera, None);
    w.set_led_output(b, 0.7);
    w.set_led_output(c, 0.9);
    assert!(w.led_on(b) && w.led_on(c));
    let s = w.read_sensors(a);
    let n = 8;
    // Yellow is the second colour block; b is in sector 0 (centred ahead), c in sector 2.
    assert!((s.camera[n] - 0.5).abs() < 1e-12 && (s.camera[n + 2] - 1.0).abs() < 1e-12, "{s:?}");
    assert!(s.camera[..n].iter().all(|&d| d == 0.0), "nothing green: {s:?}");
    assert_eq!(s.proxi_camera.map(|p| p.0), Some(0));
    assert!((s.proxi_camera.unwrap().1 - 0.5).abs() < 1e-12);
    w.set_led_output(b, 0.3); // below the threshold
    assert!(!w.led_on(b));
    let s = w.read_sensors(a);
    assert_eq!(s.camera[n], 0.0);
    assert_eq!(s.proxi_camera.map(|p| p.0), Some(1), "c at 90° is in sector 1 of 4: {s:?}");
}

#[test]
fn ambient_light_sensors_facing_the_light_read_most() {
    let cfg =
        SbotConfig { arena_num_lights: 1, arena_light_positions: vec![[1.0, 1.8]], ..quiet() };
    let mut w = SbotWorld::new(&cfg, 5).unwrap();
    w.set_robot_pose(ID, Pose::new(1.0, 1.0, 0.0));
    let al = w.read_sensors(ID).al;
    assert_eq!(al.len(), 8);
    // Slot 2 faces 90°, towards the light; slots 5-7 face away and read nothing.
    let best = (0..8).max_by(|&i, &j| al[i].total_cmp(&al[j])).unwrap();
    assert_eq!(best, 2, "{al:?}");
    assert!(al[1] > al[0] && (al[1] - al[3]).abs() < 1e-9, "{al:?}");
    assert!(al[5..8].iter().all(|&v| v == 0.0), "{al:?}");
    // Closer is brighter.
    w.set_robot_pose(ID, Pose::new(1.0, 1.5, 0.0));
    assert!(w.read_sensors(ID).al[2] > al[2]);
}

fn push(mass: f64, friction: f64, seconds: f64) -> (f64, f64) {
    let cfg = SbotConfig {
        num_boxes: 1,
        box_mass: mass,
        floor_friction_range: [friction, friction],
        ..quiet()
    };
    let mut w = SbotWorld::new(&cfg, 6).unwrap();
    let r = cfg.robot_radius;
    w.set_robot_pose(ID, Pose::new(0.4, 1.0, 0.0));
    let x0 = 0.4 + r + 0.05 + 0.02;
    w.set_box_pose(0, Pose::new(x0, 1.0, 0.0)).unwrap();
    w.set_wheels(ID, 1.0, 1.0);
    w.step(seconds);
    let b = w.box_pose(0).unwrap();
    assert!((b.y - 1.0).abs() < 1e-6, "a head-on push keeps the box on its line: {b:?}");
    (b.x - x0, w.robot_pose(ID).x - 0.4)
}

#[test]
fn a_robot_pushing_a_box_moves_it_and_floor_friction_slows_it() {
    let (light, robot) = push(0.05, 0.5, 3.0);
    assert!(light > 0.3, "light box moved {light}");
    assert!(robot > light, "the robot follows the box: {robot} vs {light}");
    let slippery = push(1.0, 0.1, 3.0).0;
    let rough = push(1.0, 0.3, 3.0).0;
    assert!(rough > 0.02 && slippery > 2.0 * rough, "slippery {slippery}, rough {rough}");
    assert!(push(1.0, 0.8, 3.0).0.abs() < 1e-4, "too much friction for one robot");
}

#[test]
fn floor_areas_have_their_own_friction_and_redraw() {
    let cfg =
        SbotConfig { floor_friction_areas: [4, 3], floor_friction_range: [0.2, 0.9], ..quiet() };
    let mut w = SbotWorld::new(&cfg, 7).unwrap();
    let cells: Vec<f64> = (0..12)
        .map(|k| {
            w.floor_friction_at(DVec2::new(
                0.25 + 0.5 * (k % 4) as f64,
                0.33 + 0.66 * (k / 4) as f64,
            ))
        })
        .collect();
    assert!(cells.iter().all(|&m| (0.2..0.9).contains(&m)), "{cells:?}");
    assert!(cells.windows(2).any(|p| p[0] != p[1]));
    // Within one area the value is the same; redrawing changes it.
    assert_eq!(
        w.floor_friction_at(DVec2::new(0.1, 0.1)),
        w.floor_friction_at(DVec2::new(0.4, 0.6))
    );
    w.randomize_floor();
    assert_ne!(w.floor_friction_at(DVec2::new(0.1, 0.1)), cells[0]);
}

#[test]
fn wheels_map_inputs_to_speeds_with_inertia() {
    let cfg = quiet();
    let mut w = SbotWorld::new(&cfg, 8).unwrap();
    w.set_robot_pose(ID, Pose::new(1.0, 1.0, 0.0));
    w.set_wheels(ID, 1.0, 0.0);
    w.step(cfg.wheel_time_constant);
    let (l, r) = w.wheel_speeds(ID);
    let expect = cfg.wheel_max_speed * (1.0 - (-1.0f64).exp());
    assert!((l - expect).abs() < 0.01 * expect && (r + expect).abs() < 0.01 * expect, "{l} {r}");
    w.step(1.0);
    let (l, r) = w.wheel_speeds(ID);
    assert!((l - cfg.wheel_max_speed).abs() < 1e-4 && (r + cfg.wheel_max_speed).abs() < 1e-4);
    // Opposite wheels spin on the spot.
    let p = w.robot_pose(ID);
    assert!((p.x - 1.0).abs() < 1e-9 && (p.y - 1.0).abs() < 1e-9, "{p:?}");
    w.set_wheels(ID, 0.5, 0.5);
    w.step(2.0);
    assert!(w.wheel_speeds(ID).0.abs() < 1e-6);
}

fn run(seed: u64) -> (Vec<Pose>, Vec<f64>) {
    let cfg = SbotConfig {
        num_robots: 2,
        num_boxes: 2,
        num_bricks: 3,
        arena_num_lights: 1,
        robot_has_light: true,
        camera_visible_colour: vec![Colour::Yellow, Colour::White],
        ..SbotConfig::default()
    };
    let mut w = SbotWorld::new(&cfg, seed).unwrap();
    let mut trace = Vec::new();
    for _ in 0..100 {
        for id in w.robot_ids().collect::<Vec<_>>() {
            let s = w.read_sensors(id);
            let front = s.ir[0] + s.ir[1] + s.ir[14];
            w.set_wheels(id, 0.9, if front > 0.3 { 0.1 } else { 0.8 });
            w.set_led(id, s.al.iter().sum::<f64>() > 0.5);
            trace.extend(s.ir.iter().chain(&s.camera));
        }
        w.step(0.1);
    }
    let mut poses: Vec<Pose> = w.robot_ids().map(|id| w.robot_pose(id)).collect();
    poses.extend((0..2).map(|i| w.box_pose(i).unwrap()));
    (poses, trace)
}

#[test]
fn runs_are_deterministic_per_seed() {
    let (a, ta) = run(11);
    let (b, tb) = run(11);
    assert_eq!(a, b);
    assert_eq!(
        ta.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        tb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    let (c, _) = run(12);
    assert_ne!(a, c);
}

#[test]
fn bad_configs_name_the_field_and_the_allowed_values() {
    let err = |c: SbotConfig| SbotWorld::new(&c, 1).unwrap_err().to_string();
    let e = err(SbotConfig { camera_num_sectors: 3, ..SbotConfig::default() });
    assert!(e.contains("sbot.camera_num_sectors") && e.contains("power of 2"), "{e}");
    let e = err(SbotConfig { ir_position: vec![0, 15], ..SbotConfig::default() });
    assert!(e.contains("sbot.ir_position[1]") && e.contains("[0, 14]"), "{e}");
    let e = err(SbotConfig { al_position: vec![3, 3], ..SbotConfig::default() });
    assert!(e.contains("sbot.al_position[1]"), "{e}");
    let e = err(SbotConfig { box_mass: 0.0, ..SbotConfig::default() });
    assert!(e.contains("sbot.box_mass") && e.contains("> 0"), "{e}");
    let e = err(SbotConfig { camera_sector_offset: 1.0, ..SbotConfig::default() });
    assert!(e.contains("sbot.camera_sector_offset") && e.contains("[0, 1)"), "{e}");
    let e = err(SbotConfig {
        arena_num_lights: 2,
        arena_light_positions: vec![[0.5, 0.5]],
        ..SbotConfig::default()
    });
    assert!(e.contains("sbot.arena_light_positions"), "{e}");
    // Unknown names are refused by serde; the thesis' `camera_offset` is accepted.
    let parsed: Result<SbotConfig, _> = toml::from_str("camera_ofset = 0.5");
    assert!(parsed.unwrap_err().to_string().contains("camera_ofset"));
    let cfg: SbotConfig = toml::from_str(
        "camera_offset = 0.5\ncamera_visible_colour = [\"green\", \"yellow\"]\nir_position = [14, 0, 1]",
    )
    .unwrap();
    assert_eq!(cfg.camera_visible_colour, vec![Colour::Green, Colour::Yellow]);
    cfg.validate().unwrap();
}
