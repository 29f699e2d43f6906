//! Arena and robot configuration: defaults validate, TOML round-trips, bad input is named.

use evojit_sim::*;

#[test]
fn default_arena_validates_and_roundtrips_through_toml() {
    let arena = ArenaConfig::default();
    arena.validate().unwrap();
    let text = toml::to_string(&arena).unwrap();
    let back: ArenaConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, arena);
    RobotSpec::khepera().validate("robot").unwrap();
    let spec: RobotSpec = toml::from_str(&toml::to_string(&RobotSpec::khepera()).unwrap()).unwrap();
    assert_eq!(spec, RobotSpec::khepera());
}

#[test]
fn embedded_toml_parses() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Experiment {
        arena: ArenaConfig,
    }
    let text = r#"
        [arena]
        name = "box-pushing"
        [arena.physics]
        time_step = 0.005
        [[arena.walls]]
        points = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        closed = true
        boundary = true
        [[arena.boxes]]
        shape = { type = "rect", width = 0.05, height = 0.05 }
        position = [0.5, 0.5]
        mass = 0.03
        floor_friction = 0.4
        [[arena.obstacles]]
        shape = { type = "polygon", points = [[0.0, 0.0], [0.04, 0.0], [0.0, 0.04]] }
        position = [0.2, 0.2]
        mass = 1.0
        floor_friction = 0.5
        fixed = true
        [[arena.lights]]
        position = [0.9, 0.9]
        intensity = 0.5
    "#;
    let exp: Experiment = toml::from_str(text).unwrap();
    exp.arena.validate().unwrap();
    assert_eq!(exp.arena.physics.time_step, 0.005);
    assert_eq!(exp.arena.physics.wall_friction, PhysicsConfig::default().wall_friction);
    let world = World::new(&exp.arena, 0).unwrap();
    assert_eq!(world.bodies().count(), 2);
    // Polygon bodies are re-centred on their centre of mass (0.2 + 0.04/3).
    let tri = world.body_pose(BodyKind::Obstacle, 0).unwrap();
    assert!((tri.x - (0.2 + 0.04 / 3.0)).abs() < 1e-6, "{tri:?}");
}

#[test]
fn unknown_fields_are_rejected() {
    let bad = r#"
        walls = [{ points = [[0.0, 0.0], [1.0, 0.0]] }]
        frobnicate = 3
    "#;
    let err = toml::from_str::<ArenaConfig>(bad).unwrap_err().to_string();
    assert!(err.contains("frobnicate"), "{err}");
    let bad_shape = r#"
        walls = [{ points = [[0.0, 0.0], [1.0, 0.0]] }]
        [[boxes]]
        shape = { type = "rect", width = 0.05, height = 0.05, depth = 1.0 }
        position = [0.5, 0.5]
        mass = 0.03
        floor_friction = 0.4
    "#;
    let err = toml::from_str::<ArenaConfig>(bad_shape).unwrap_err().to_string();
    assert!(err.contains("depth"), "{err}");
    let bad_kind = r#"
        walls = [{ points = [[0.0, 0.0], [1.0, 0.0]] }]
        [[boxes]]
        shape = { type = "star", radius = 1.0 }
        position = [0.5, 0.5]
        mass = 0.03
        floor_friction = 0.4
    "#;
    assert!(toml::from_str::<ArenaConfig>(bad_kind).is_err());
}

#[test]
fn malformed_configs_name_the_field() {
    let mut a = ArenaConfig::default();
    a.obstacles[2].mass = -1.0;
    let e = a.validate().unwrap_err();
    assert_eq!(e.field, "arena.obstacles[2].mass");
    assert_eq!(e.to_string(), "arena.obstacles[2].mass = -1.0: must be > 0");
    assert!(World::new(&a, 0).is_err());

    type Mutation = Box<dyn Fn(&mut ArenaConfig)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (Box::new(|a| a.physics.time_step = 0.0), "arena.physics.time_step"),
        (Box::new(|a| a.physics.contact_spin_damping = 1.5), "arena.physics.contact_spin_damping"),
        (Box::new(|a| a.physics.solver_iterations = 0), "arena.physics.solver_iterations"),
        (Box::new(|a| a.walls.clear()), "arena.walls"),
        (Box::new(|a| a.walls[0].points.truncate(2)), "arena.walls[0].points"),
        (Box::new(|a| a.walls[0].points[3] = [f64::NAN, 0.0]), "arena.walls[0].points[3]"),
        (Box::new(|a| a.walls[0].closed = false), "arena.walls[0].boundary"),
        (Box::new(|a| a.obstacles[0].floor_friction = -0.1), "arena.obstacles[0].floor_friction"),
        (
            Box::new(|a| a.obstacles[0].shape = ShapeConfig::Circle { radius: 0.0 }),
            "arena.obstacles[0].shape.radius",
        ),
        (
            Box::new(|a| {
                a.obstacles[1].shape =
                    ShapeConfig::Polygon { points: vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]] }
            }),
            "arena.obstacles[1].shape.points",
        ),
        (
            Box::new(|a| a.lights.push(LightConfig { position: [0.1, 0.1], intensity: -2.0 })),
            "arena.lights[0].intensity",
        ),
    ];
    for (mutate, field) in cases {
        let mut a = ArenaConfig::default();
        mutate(&mut a);
        let e = a.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
}

#[test]
fn bad_robot_specs_are_rejected_not_panicking() {
    let mut world = World::new(&ArenaConfig::default(), 0).unwrap();
    let mut spec = RobotSpec::khepera();
    spec.ir_model.c = 0.5; // c must exceed x0² = 0.81, else the curve has a pole
    match world.add_robot(spec, Pose::new(0.45, 0.35, 0.0)) {
        Err(SimError::Config(e)) => assert_eq!(e.field, "robot.ir_model.c"),
        other => panic!("{other:?}"),
    }
    let mut spec = RobotSpec::khepera();
    spec.axle = 0.2;
    assert!(world.add_robot(spec, Pose::new(0.45, 0.35, 0.0)).is_err());
    assert!(world.add_robot(RobotSpec::khepera(), Pose::new(f64::NAN, 0.0, 0.0)).is_err());
    // Motor levels out of range are clamped to the Khepera's −7..=8.
    let id = world.add_robot(RobotSpec::khepera(), Pose::new(0.45, 0.35, 0.0)).unwrap();
    world.set_motors(id, 100, -100);
    assert_eq!(world.robot(id).levels(), (8, -7));
    assert!(!world.set_action(id, 256));
    // A crowded arena reports failure instead of looping forever.
    let mut tiny = World::new(&ArenaConfig::rectangle(0.05, 0.05), 0).unwrap();
    assert!(matches!(tiny.random_free_pose(0.0275, 0.0), Err(SimError::NoFreePose { .. })));
}
