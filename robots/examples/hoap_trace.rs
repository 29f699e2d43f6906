//! Diagnoses the HOAP-1 experiment (seed 004): why do the situations take ~25 of 30 steps
//! before learning? For the test situations of finished runs (their `checkpoint.json` and
//! `model.json`) it compares the GP program's steps in the ideal simulator from the same
//! start with its greedy steps on the HOAP model (initial tables), prints step-by-step
//! traces (classes, node, chosen real action, box held, distances), and measures how much
//! each of the model's departures from the ideal simulator costs by switching it off.
//!
//! `cargo run --release -p evojit-robots --example hoap_trace -- FILE.toml RUNDIR... [--trace K]`

use std::path::Path;

use evojit_engine::rl::QLearner;
use evojit_engine::tree::control::{self, World};
use evojit_engine::tree::{Node, PrimitiveSet, Tree, TreeModel};
use evojit_robots::boxpush::gp::{IdealWorld, stream};
use evojit_robots::boxpush::learn::{self, DQ_BINS, Driver};
use evojit_robots::boxpush::real_config::RealConfig;
use evojit_sim::boxpush::{IdealSim, LegPush, RealRobot, Scene, Seen};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value as Json;

fn load(dir: &Path) -> anyhow::Result<(Tree, Vec<Scene>)> {
    let (_, tree) = TreeModel::load(&dir.join("model.json"))?;
    let state: Json = serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoint.json"))?)?;
    let sits = serde_json::from_value(state["state"]["situations"].clone())?;
    Ok((tree, sits))
}

/// Steps of the program in the ideal simulator from `scene` (box overlapping the goal), or
/// `None` within `max`.
fn ideal_steps(
    c: &RealConfig,
    tree: &Tree,
    set: &PrimitiveSet,
    scene: Scene,
    max: usize,
) -> Option<usize> {
    let mut w = IdealWorld { sim: IdealSim::new(&c.gp.world, scene), idle_limit: 0 };
    let n = control::run_trial(tree, set, &mut w, max).ok()?;
    w.sim.reached().then_some(n)
}

/// The real actions of each action node's columns (`[nodes]`).
fn by_terminal(c: &RealConfig) -> Vec<Vec<usize>> {
    [&c.nodes.move_forward, &c.nodes.turn_left, &c.nodes.turn_right]
        .iter()
        .map(|v| v.iter().filter_map(|a| c.robot.params.action(a)).collect())
        .collect()
}

/// Greedy tests of the initial tables: (mean steps with failures at the limit, success).
fn hoap(
    c: &RealConfig,
    tree: &Tree,
    set: &PrimitiveSet,
    scene: Scene,
    reps: usize,
    tag: u64,
) -> (f64, f64, f64) {
    let by = by_terminal(c);
    let d = Driver::gprl(tree, set, &by);
    let init = QLearner::new(c.rl.params, learn::initial_tables(c, &d));
    let (mut steps, mut ok, mut tr) = (0.0, 0.0, 0.0);
    for rep in 0..reps {
        let mut rng = stream(c.run.seed, tag + rep as u64);
        let mut l = init.clone();
        let (e, _) = learn::episode(c, &d, &mut l, scene, &mut rng, None, &mut [0; DQ_BINS]);
        steps += if e.reached { e.steps } else { c.robot.max_steps } as f64;
        ok += f64::from(u8::from(e.reached));
        tr += e.transitions as f64;
    }
    let n = reps as f64;
    (steps / n, ok / n, tr / n)
}

/// A greedy initial-table run that prints every step.
struct Trace<'a> {
    c: &'a RealConfig,
    d: &'a Driver<'a>,
    l: &'a QLearner,
    r: RealRobot,
    rng: Xoshiro256PlusPlus,
    pending: Option<(usize, usize, usize)>,
    steps: usize,
    done: bool,
    names: Vec<&'static str>,
}

fn name(c: &RealConfig, s: Seen, goal: bool) -> String {
    let (v, b) = if goal {
        (&c.robot.params.goal_view, &c.robot.goal_bands)
    } else {
        (&c.robot.params.box_view, &c.robot.box_bands)
    };
    let bands: Vec<&str> = b.iter().map(String::as_str).collect();
    v.name(v.index(s), &bands)
}

impl World for Trace<'_> {
    fn sense(&self, sensor: usize) -> usize {
        learn::program_sense(&self.r, sensor)
    }
    fn act(&mut self, term: usize, node: usize) {
        let s = learn::real_state(self.c, &self.r);
        let t = self.d.node_table[node];
        let col = match self.pending {
            Some((n, st, col)) if n == node && st == s => col,
            _ => self.l.best(t, s).0,
        };
        let fresh = !matches!(self.pending, Some((n, st, _)) if n == node && st == s);
        self.pending = Some((node, s, col));
        let a = self.d.columns[t][col];
        let sc = self.r.scene;
        let (ba, bl) = sc.local(sc.box_at);
        let (ga, gl) = sc.local(sc.goal);
        println!(
            "  {:2} {:26} {:18} node {:3} {:12} -> {:26} {} box ({:+.2},{:+.2}) goal ({:+.2},{:+.2}) d(box,goal) {:.2}{}",
            self.steps,
            name(self.c, self.r.box_seen(), false),
            name(self.c, self.r.goal_seen(), true),
            node,
            self.names[term],
            self.c.robot.params.actions[a].name,
            if fresh { "new" } else { "rep" },
            ba,
            bl,
            ga,
            gl,
            self.r.box_goal_distance(),
            if self.r.held() { " held" } else { "" }
        );
        self.r.act(a, &mut self.rng);
        self.steps += 1;
        if let Some((boxes, goals)) = self.c.success_classes() {
            let p = &self.c.robot.params;
            self.done = boxes[p.box_view.index(self.r.box_seen())]
                && goals[p.goal_view.index(self.r.goal_seen())];
        }
    }
    fn done(&self) -> bool {
        self.done
    }
}

fn trace(c: &RealConfig, tree: &Tree, set: &PrimitiveSet, scene: Scene, tag: u64) {
    let by = by_terminal(c);
    let d = Driver::gprl(tree, set, &by);
    let l = QLearner::new(c.rl.params, learn::initial_tables(c, &d));
    let mut w = Trace {
        c,
        d: &d,
        l: &l,
        r: RealRobot::new(&c.robot.params, scene),
        rng: stream(c.run.seed, tag),
        pending: None,
        steps: 0,
        done: false,
        names: vec!["move_forward", "turn_left", "turn_right"],
    };
    let n = control::run_trial(tree, set, &mut w, c.robot.max_steps).unwrap();
    println!(
        "  end after {n}: {} / {} done {}",
        name(c, w.r.box_seen(), false),
        name(c, w.r.goal_seen(), true),
        w.done
    );
}

/// The turn + sidestep actions sidestep as far as orbiting a touching box needs.
fn orbit(c: &mut RealConfig) {
    for a in &mut c.robot.params.actions {
        if a.turn_deg != 0.0 && a.lateral != 0.0 {
            a.lateral = 0.11 * a.lateral.signum();
        }
    }
}

/// A box in front of a leg (within the body's radius of the axis) is pushed forward with
/// probability `p`.
fn leg(c: &mut RealConfig, p: f64) {
    let w = c.robot.params.body.robot_radius;
    c.robot.params.body.leg_push = Some(LegPush { half_width: w, forward: p });
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: hoap_trace FILE.toml RUNDIR... [--trace K]");
    let base: RealConfig = toml::from_str(&std::fs::read_to_string(&args[1])?)?;
    base.validate().map_err(|e| anyhow::anyhow!(e))?;
    let mut dirs = Vec::new();
    let mut trace_k: Option<usize> = None;
    let mut trace_v = 0;
    let mut it = args[2..].iter();
    while let Some(a) = it.next() {
        if a == "--trace" {
            trace_k = Some(it.next().unwrap().parse()?);
        } else if a == "--variant" {
            trace_v = it.next().unwrap().parse()?;
        } else {
            dirs.push(a.clone());
        }
    }
    let set = PrimitiveSet::box_pushing();
    // Variants: each removes one departure of the HOAP model from the ideal simulator.
    type Edit = fn(&mut RealConfig);
    let variants: Vec<(&str, Edit)> = vec![
        ("shipped", |_| {}),
        ("success: box overlaps goal", |c| c.robot.success = None),
        ("max_steps 100", |c| c.robot.max_steps = 100),
        ("forward 0.1", |c| c.robot.params.actions[0].forward = 0.1),
        ("no turn drift", |c| {
            for a in &mut c.robot.params.actions {
                if a.turn_deg != 0.0 {
                    a.forward = 0.0;
                }
            }
        }),
        ("hold_keep_turn 1", |c| c.robot.params.body.hold_keep_turn = 1.0),
        ("no noise", |c| {
            for a in &mut c.robot.params.actions {
                a.forward_sd = 0.0;
                a.lateral_sd = 0.0;
                a.turn_sd_deg = 0.0;
            }
            c.robot.params.body.slide_sd = 0.0;
            c.robot.params.body.push_noise_sd = 0.0;
        }),
        ("fov 60 (as GP)", |c| {
            c.robot.params.box_view.fov_half_deg = 60.0;
            c.robot.params.goal_view.fov_half_deg = 60.0;
        }),
        ("center 15 (as GP)", |c| {
            c.robot.params.box_view.center_half_deg = 15.0;
            c.robot.params.goal_view.center_half_deg = 15.0;
        }),
        ("no centre-preferred turn+sidestep", |c| c.nodes.center_preferred = None),
        ("turn+sidestep orbits (0.11 m)", orbit),
        ("leg push 0.75", |c| leg(c, 0.75)),
        ("leg push 1.0", |c| leg(c, 1.0)),
        ("leg push 0.75 + straight 0.12", |c| {
            leg(c, 0.75);
            c.robot.params.box_view.straight.as_mut().unwrap().lateral = 0.12;
        }),
        ("leg push 0.75 + orbit", |c| {
            leg(c, 0.75);
            orbit(c);
        }),
        ("leg push 0.75 + orbit + straight 0.12", |c| {
            leg(c, 0.75);
            orbit(c);
            c.robot.params.box_view.straight.as_mut().unwrap().lateral = 0.12;
        }),
    ];
    let reps = 30;
    let mut sums = vec![(0.0, 0.0, 0.0); variants.len()];
    let mut ideal_ok = (0, 0, 0.0);
    let mut count = 0;
    for dir in &dirs {
        let (tree, sits) = load(Path::new(dir))?;
        let mut c = base.clone();
        let seed: Json =
            serde_json::from_str(&std::fs::read_to_string(Path::new(dir).join("header.json"))?)?;
        c.run.seed = seed["seed"].as_u64().unwrap_or(1);
        let terms = tree.nodes.iter().filter(|n| matches!(n, Node::Term(_))).count();
        println!("{dir}: seed {} program {} nodes, {terms} action nodes", c.run.seed, tree.len());
        for (k, &scene) in sits.iter().enumerate() {
            let id = ideal_steps(&c, &tree, &set, scene, 100);
            let id30 = ideal_steps(&c, &tree, &set, scene, 30);
            ideal_ok.0 += usize::from(id.is_some());
            ideal_ok.1 += usize::from(id30.is_some());
            ideal_ok.2 += id.unwrap_or(100) as f64;
            count += 1;
            let mut line = format!("  sit {k}: ideal {:?}", id);
            for (v, (vn, edit)) in variants.iter().enumerate() {
                let mut cv = c.clone();
                edit(&mut cv);
                let (s, ok, tr) = hoap(&cv, &tree, &set, scene, reps, 7 << 40);
                sums[v].0 += s;
                sums[v].1 += ok;
                sums[v].2 += tr;
                if v < 3 {
                    line += &format!(" | {vn}: {s:.1} ok {ok:.2}");
                }
            }
            println!("{line}");
            if trace_k == Some(k) {
                let mut cv = c.clone();
                variants[trace_v].1(&mut cv);
                for rep in 0..3 {
                    println!(" trace sit {k} run {rep} ({})", variants[trace_v].0);
                    trace(&cv, &tree, &set, scene, (7 << 40) + rep);
                }
            }
        }
    }
    let n = count as f64;
    println!(
        "\n{count} situations: ideal simulator reaches the goal in {} (within 30: {}), mean steps {:.1}",
        ideal_ok.0,
        ideal_ok.1,
        ideal_ok.2 / n
    );
    for (v, (vn, _)) in variants.iter().enumerate() {
        println!(
            "  {vn:36} greedy initial: steps {:5.1}  success {:.2}  transitions {:.1}",
            sums[v].0 / n,
            sums[v].1 / n,
            sums[v].2 / n
        );
    }
    Ok(())
}
