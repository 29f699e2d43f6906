//! Where the AIBO situations' steps go (docs/gprl.md, session 5 diagnosis): for a finished
//! `aibo` run directory, the GP program's steps in the ideal simulator from each situation's
//! start against the real robot's (greedy, initial tables: every node takes its preferred
//! action), a trace of one real run per situation (box and goal classes, the node's
//! terminal, the real action), and over random starts how ideal and real steps relate.
//!
//! `cargo run --release -p evojit-robots --example aibo_probe -- FILE.toml RUN_DIR [TRACE=1]`

use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::{Node, PrimitiveSet, TreeModel};
use evojit_robots::boxpush::gp::{IdealWorld, stream};
use evojit_robots::boxpush::learn;
use evojit_robots::boxpush::real_config::RealConfig;
use evojit_sim::boxpush::{Dir, IdealSim, RealRobot, Scene, Seen};

struct Probe<'a> {
    cfg: &'a RealConfig,
    robot: RealRobot,
    rng: rand_xoshiro::Xoshiro256PlusPlus,
    pref: [usize; 3],
    steps: usize,
    reached: bool,
    log: Vec<String>,
    terms: Vec<usize>,
    /// Steps taken with the box lost, in a straight class, in near left/right; box losses.
    lost: usize,
    straight: usize,
    near_side: usize,
    losses: usize,
}

impl World for Probe<'_> {
    fn sense(&self, sensor: usize) -> usize {
        learn::program_sense(&self.robot, sensor)
    }
    fn act(&mut self, action: usize, _node: usize) {
        let p = &self.cfg.robot.params;
        let bands: Vec<&str> = self.cfg.robot.box_bands.iter().map(String::as_str).collect();
        let b = p.box_view.name(p.box_view.index(self.robot.box_seen()), &bands);
        let g = p.goal_view.name(p.goal_view.index(self.robot.goal_seen()), &bands);
        let a = self.pref[action];
        let held = self.robot.held();
        let before = self.robot.box_seen();
        match before {
            Seen::Lost { .. } => self.lost += 1,
            Seen::Straight { .. } => self.straight += 1,
            Seen::In { band: 0, dir } if dir != Dir::Center => self.near_side += 1,
            _ => {}
        }
        self.robot.act(a, &mut self.rng);
        self.steps += 1;
        self.losses += usize::from(
            !matches!(before, Seen::Lost { .. })
                && matches!(self.robot.box_seen(), Seen::Lost { .. }),
        );
        self.terms.push(action);
        self.log.push(format!(
            "{:>2} box {b:<18} goal {g:<14} {} -> {}{}",
            self.steps,
            ["F", "L", "R"][action],
            p.actions[a].name,
            if held { " (held)" } else { "" }
        ));
        self.reached = self.robot.reached();
    }
    fn done(&self) -> bool {
        self.reached || learn::off_field(self.cfg, &self.robot.scene)
    }
}

fn ideal_steps(
    cfg: &RealConfig,
    tree: &evojit_engine::tree::Tree,
    set: &PrimitiveSet,
    s: Scene,
) -> Option<usize> {
    let mut w = IdealWorld { sim: IdealSim::new(&cfg.gp.world, s), idle_limit: 0 };
    let n = control::run_trial(tree, set, &mut w, cfg.robot.max_steps).ok()?;
    w.sim.reached().then_some(n)
}

fn run_real<'a>(
    cfg: &'a RealConfig,
    tree: &evojit_engine::tree::Tree,
    set: &PrimitiveSet,
    pref: [usize; 3],
    s: Scene,
    k: u64,
) -> Probe<'a> {
    let mut w = Probe {
        cfg,
        robot: RealRobot::new(&cfg.robot.params, s),
        rng: stream(99, k),
        pref,
        steps: 0,
        reached: false,
        log: Vec::new(),
        terms: Vec::new(),
        lost: 0,
        straight: 0,
        near_side: 0,
        losses: 0,
    };
    let _ = control::run_trial(tree, set, &mut w, cfg.robot.max_steps);
    w
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: aibo_probe FILE.toml RUN_DIR [TRACE]");
    let cfg: RealConfig = toml::from_str(&std::fs::read_to_string(&args[1])?)?;
    let dir = std::path::Path::new(&args[2]);
    let trace: usize = args.get(3).map_or(Ok(1), |s| s.parse())?;
    let (_, tree) = TreeModel::load(&dir.join("model.json"))?;
    let set = PrimitiveSet::box_pushing();
    let ck: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoint.json"))?)?;
    let sits: Vec<Scene> = serde_json::from_value(ck["state"]["situations"].clone())?;
    let p = &cfg.robot.params;
    let id = |v: &[String]| p.action(&v[0]).unwrap();
    let pref = [id(&cfg.nodes.move_forward), id(&cfg.nodes.turn_left), id(&cfg.nodes.turn_right)];
    let actions = tree.nodes.iter().filter(|n| matches!(n, Node::Term(_))).count();
    println!("program: {} nodes, {} action nodes", tree.len(), actions);
    let cfg = &cfg;
    let real = |s: Scene, k: u64| run_real(cfg, &tree, &set, pref, s, k);
    for (i, s) in sits.iter().enumerate() {
        let ideal = ideal_steps(cfg, &tree, &set, *s);
        let runs: Vec<Probe> = (0..30).map(|r| real(*s, (i * 1000 + r) as u64)).collect();
        let ok: Vec<&Probe> = runs.iter().filter(|w| w.reached).collect();
        let mean_ok = ok.iter().map(|w| w.steps as f64).sum::<f64>() / ok.len().max(1) as f64;
        let counted = runs
            .iter()
            .map(|w| if w.reached { w.steps } else { cfg.robot.max_steps } as f64)
            .sum::<f64>()
            / 30.0;
        let turns = runs
            .iter()
            .map(|w| w.terms.iter().filter(|&&t| t != 0).count() as f64 / w.steps.max(1) as f64)
            .sum::<f64>()
            / 30.0;
        println!(
            "situation {i}: box {:.2} m from goal, robot {:.2} m from box; ideal {:?}; real success {}/30, steps of successes {:.1}, counted {:.1}; turn share {:.2}",
            s.box_at.norm(),
            s.robot.minus(s.box_at).norm(),
            ideal,
            ok.len(),
            mean_ok,
            counted,
            turns
        );
        for w in runs.iter().take(trace) {
            for l in &w.log {
                println!("    {l}");
            }
            println!("    reached {}", w.reached);
        }
    }
    // Random starts: ideal steps against real.
    let mut rng = stream(7, 7);
    let (mut n, mut both, mut sum_i, mut sum_r, mut ideal_fail, mut real_fail) =
        (0, 0, 0.0, 0.0, 0, 0);
    let mut rows = Vec::new();
    let mut modes = [[0.0f64; 6]; 2];
    for k in 0..200 {
        let s = learn::draw_start(cfg, &mut rng);
        let ideal = ideal_steps(cfg, &tree, &set, s);
        let runs: Vec<Probe> = (0..5).map(|r| real(s, 500_000 + (k * 10 + r) as u64)).collect();
        let ok = runs.iter().filter(|w| w.reached).count();
        let counted = runs
            .iter()
            .map(|w| if w.reached { w.steps } else { cfg.robot.max_steps } as f64)
            .sum::<f64>()
            / 5.0;
        n += 1;
        match ideal {
            Some(i) if ok > 0 => {
                both += 1;
                sum_i += i as f64;
                sum_r += counted;
            }
            None => ideal_fail += 1,
            _ => {}
        }
        real_fail += 5 - ok;
        rows.push((ideal, counted, ok));
        for w in &runs {
            let k = usize::from(w.reached);
            modes[k][0] += w.steps as f64;
            modes[k][1] += w.lost as f64;
            modes[k][2] += w.straight as f64;
            modes[k][3] += w.near_side as f64;
            modes[k][4] += w.losses as f64;
            modes[k][5] += 1.0;
        }
    }
    println!(
        "random starts: {n}; ideal fails {ideal_fail}; real runs failed {real_fail}/{}; where both: ideal {:.1} real {:.1}",
        n * 5,
        sum_i / both as f64,
        sum_r / both as f64
    );
    for (k, m) in modes.iter().enumerate() {
        let n = m[5].max(1.0);
        println!(
            "{} runs {}: steps {:.1}, box lost {:.1}, straight {:.1}, near left/right {:.1} (steps per run), box losses {:.2}",
            if k == 1 { "successful" } else { "failed" },
            m[5],
            m[0] / n,
            m[1] / n,
            m[2] / n,
            m[3] / n,
            m[4] / n
        );
    }
    let hard_len =
        rows.iter().filter(|r| r.1 > 25.0 && r.2 as f64 / 5.0 >= 0.3).collect::<Vec<_>>();
    let hi = hard_len.iter().filter_map(|r| r.0).map(|i| i as f64).sum::<f64>()
        / hard_len.len().max(1) as f64;
    println!(
        "screened hard (>25 steps, >=30 % success): {}; their ideal steps {:.1}",
        hard_len.len(),
        hi
    );
    let mut hist = [0usize; 8];
    for r in &rows {
        if let Some(i) = r.0 {
            hist[(i / 10).min(7)] += 1;
        }
    }
    println!("ideal steps histogram (tens): {hist:?}");
    let gap = rows
        .iter()
        .filter(|r| matches!(r.0, Some(i) if r.1 - i as f64 > 15.0) && r.2 as f64 / 5.0 >= 0.3)
        .count();
    println!("gap (real - ideal > 15 steps, >=30 % success): {gap}");
    Ok(())
}
