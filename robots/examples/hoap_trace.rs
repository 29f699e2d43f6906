//! Diagnoses the HOAP-1 experiment (seed 004): why do the situations take ~25 of 30 steps
//! before learning? For the test situations of finished runs (their `checkpoint.json` and
//! `model.json`) it compares the GP program's steps in the ideal simulator from the same
//! start with its greedy steps on the HOAP model (initial tables), prints step-by-step
//! traces (classes, node, chosen real action, box held, distances), and measures how much
//! each of the model's departures from the ideal simulator costs by switching it off.
//!
//! With `--retest REPS` it measures the noise of `after_better` instead: each run's learnt
//! tables (`tables.json`) tested again on other noise streams and with `REPS` runs per
//! situation; `--losses` adds how the greedy runs before and after learning end.
//!
//! `cargo run --release -p evojit-robots --example hoap_trace -- FILE.toml RUNDIR... [--trace K]
//! [--variant V] [--retest REPS] [--losses]`

use std::path::Path;

use evojit_engine::rl::QLearner;
use evojit_engine::tree::control;
use evojit_engine::tree::{Node, PrimitiveSet, Tree, TreeModel};
use evojit_robots::boxpush::gp::{IdealWorld, stream};
use evojit_robots::boxpush::learn::{self, DQ_BINS, Driver, StepView};
use evojit_robots::boxpush::real_config::RealConfig;
use evojit_robots::boxpush::stats::mean_sd;
use evojit_sim::boxpush::{IdealSim, LegPush, RealRobot, Scene, Seen};
use rayon::prelude::*;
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

/// A greedy run of tables `l` (`learn::episode`'s greedy test itself) that prints every
/// step if asked, and counts the decisions taken in states whose row of `l` still holds
/// `init`'s values (never updated while learning).
struct Trace {
    /// The robot as the run ended.
    r: RealRobot,
    steps: usize,
    /// Reached the goal; ended off the field.
    done: bool,
    out: bool,
    decisions: usize,
    untouched: usize,
    /// Decisions whose greedy column differs from `init`'s; of them, with the row's best value
    /// at most the preferred initial value (no reward has reached the row: the bias moved).
    changed: usize,
    changed_uninformed: usize,
    lost_box: usize,
    lost_goal: usize,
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

/// One greedy run of `l` from `scene` on noise stream `tag`; prints it if `print`.
fn run(
    c: &RealConfig,
    d: &Driver,
    l: &QLearner,
    init: &QLearner,
    scene: Scene,
    tag: u64,
    print: bool,
) -> Trace {
    const NAMES: [&str; 3] = ["move_forward", "turn_left", "turn_right"];
    let (mut untouched, mut changed, mut changed_uninformed, mut k) = (0, 0, 0, 0);
    let mut observe = |v: &StepView| {
        let (t, s) = (v.table, v.state);
        if v.fresh {
            let n = l.tables[t].actions;
            let row = s * n..(s + 1) * n;
            untouched += usize::from(l.tables[t].q[row.clone()] == init.tables[t].q[row]);
            if v.column != init.best(t, s).0 {
                changed += 1;
                changed_uninformed += usize::from(l.best(t, s).1 <= c.nodes.preferred_value);
            }
        }
        if print {
            let r = v.robot;
            let sc = r.scene;
            let (ba, bl) = sc.local(sc.box_at);
            let (ga, gl) = sc.local(sc.goal);
            println!(
                "  {:2} {:26} {:18} node {:3} {:12} -> {:26} {} box ({:+.2},{:+.2}) goal ({:+.2},{:+.2}) d(box,goal) {:.2}{}",
                k,
                name(c, r.box_seen(), false),
                name(c, r.goal_seen(), true),
                v.node,
                NAMES[v.terminal],
                c.robot.params.actions[v.action].name,
                if v.fresh { "new" } else { "rep" },
                ba,
                bl,
                ga,
                gl,
                r.box_goal_distance(),
                if r.held() { " held" } else { "" }
            );
        }
        k += 1;
    };
    let mut rng = stream(c.run.seed, tag);
    let mut learner = l.clone();
    let (e, _, r) = learn::episode_observed(
        c,
        d,
        &mut learner,
        scene,
        &mut rng,
        None,
        &mut [0; DQ_BINS],
        &mut observe,
    );
    let out = learn::off_field(c, &r.scene);
    if print {
        println!(
            "  end after {}: {} / {} done {}",
            e.steps,
            name(c, r.box_seen(), false),
            name(c, r.goal_seen(), true),
            e.reached
        );
    }
    Trace {
        r,
        steps: e.steps,
        done: e.reached,
        out,
        decisions: e.transitions,
        untouched,
        changed,
        changed_uninformed,
        lost_box: e.lost_box,
        lost_goal: e.lost_goal,
    }
}

fn trace(c: &RealConfig, tree: &Tree, set: &PrimitiveSet, scene: Scene, tag: u64) {
    let by = by_terminal(c);
    let d = Driver::gprl(tree, set, &by);
    let l = QLearner::new(c.rl.params, learn::initial_tables(c, &d));
    run(c, &d, &l, &l, scene, tag, true);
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

/// The test stream family of the batch's greedy tests (`real_family`'s `TAG_TEST`): run `rep`
/// of situation `i` uses `stream(seed, TAG_TEST + i * 100_000 + rep)`.
const TAG_TEST: u64 = 3 << 40;

/// The learnt GP+RL tables of a finished run.
fn learnt(dir: &Path) -> anyhow::Result<QLearner> {
    let t: Vec<(String, QLearner)> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("tables.json"))?)?;
    t.into_iter()
        .find(|(n, _)| n == "gprl")
        .map(|(_, l)| l)
        .ok_or_else(|| anyhow::anyhow!("{}: no gprl tables", dir.display()))
}

/// Per situation and run, the greedy steps (a failure counts the step limit) and transitions
/// of `l` over `reps` runs of the stream family `tag`.
fn runs(
    c: &RealConfig,
    d: &Driver,
    l: &QLearner,
    sits: &[Scene],
    reps: usize,
    tag: u64,
) -> Vec<Vec<(f64, f64)>> {
    sits.par_iter()
        .enumerate()
        .map(|(i, &scene)| {
            (0..reps)
                .map(|rep| {
                    let tag = tag + (i * 100_000 + rep) as u64;
                    let w = run(c, d, l, l, scene, tag, false);
                    let steps = if w.done { w.steps } else { c.robot.max_steps };
                    (steps as f64, w.decisions as f64)
                })
                .collect()
        })
        .collect()
}

/// The means of [`runs`] per situation.
fn means(v: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    v.iter()
        .map(|r| {
            let n = r.len() as f64;
            (r.iter().map(|x| x.0).sum::<f64>() / n, r.iter().map(|x| x.1).sum::<f64>() / n)
        })
        .collect()
}

/// Situations where `after` needs fewer steps (transitions) than `before`.
fn better(before: &[(f64, f64)], after: &[(f64, f64)]) -> (usize, usize) {
    let by =
        |f: fn(&(f64, f64)) -> f64| before.iter().zip(after).filter(|(b, a)| f(a) < f(b)).count();
    (by(|x| x.0), by(|x| x.1))
}

/// How greedy runs end, summed over runs: reached, left the field, and at the step limit
/// with the box lost, the goal lost (box in view), both in view; the box on the goal area
/// at the limit without the camera rule firing; box / goal losses; decisions, of them in
/// rows never updated by learning.
#[derive(Default, Clone, Copy)]
struct Ends {
    runs: usize,
    reached: usize,
    out: usize,
    box_lost: usize,
    goal_lost: usize,
    both_seen: usize,
    on_goal: usize,
    lost_box: usize,
    lost_goal: usize,
    decisions: usize,
    untouched: usize,
    changed: usize,
    changed_uninformed: usize,
    steps_ok: usize,
    /// Runs recognised as done (004 §3.1.2's camera rule) with the box not on the goal area.
    recognised_off_goal: usize,
}

impl Ends {
    fn add(&mut self, w: &Trace) {
        let lost = |x: Seen| matches!(x, Seen::Lost { .. });
        self.runs += 1;
        self.lost_box += w.lost_box;
        self.lost_goal += w.lost_goal;
        self.decisions += w.decisions;
        self.untouched += w.untouched;
        self.changed += w.changed;
        self.changed_uninformed += w.changed_uninformed;
        if w.done {
            self.reached += 1;
            self.steps_ok += w.steps;
            self.recognised_off_goal += usize::from(!w.r.reached());
        } else if w.out {
            self.out += 1;
        } else {
            self.on_goal += usize::from(w.r.reached());
            if lost(w.r.box_seen()) {
                self.box_lost += 1;
            } else if lost(w.r.goal_seen()) {
                self.goal_lost += 1;
            } else {
                self.both_seen += 1;
            }
        }
    }
    fn print(&self, label: &str) {
        let n = self.runs as f64;
        let f = |x: usize| x as f64 / n;
        println!(
            "  {label:7} runs {}: reached {:.2} (in {:.1} steps; of them with the box not on the goal area {:.2}), out of field {:.2}, at the limit with box lost {:.2}, goal lost {:.2}, both in view {:.2} (box on the goal area {:.2}); per run box lost {:.2}x goal lost {:.2}x; decisions {:.1}, in never-updated rows {:.2}, another action than the initial tables' {:.2}, of them in rows no reward has reached {:.2}",
            self.runs,
            f(self.reached),
            self.steps_ok as f64 / self.reached.max(1) as f64,
            self.recognised_off_goal as f64 / self.reached.max(1) as f64,
            f(self.out),
            f(self.box_lost),
            f(self.goal_lost),
            f(self.both_seen),
            f(self.on_goal),
            f(self.lost_box),
            f(self.lost_goal),
            f(self.decisions),
            self.untouched as f64 / self.decisions.max(1) as f64,
            self.changed as f64 / self.decisions.max(1) as f64,
            self.changed_uninformed as f64 / self.changed.max(1) as f64
        );
    }
}

/// `--retest REPS`: the noise of `after_better` itself. The learnt tables of every run are
/// tested again, before and after, on the batch's own test streams with 30 and 10 x `REPS`
/// runs (a check: they give the batch's counts for those `test_repeats`), on three other
/// stream families with 30 runs, three with `REPS` and one with 10 x `REPS`. `--losses`:
/// how the greedy runs before and after learning end (30 runs per situation).
fn retest(base: &RealConfig, dirs: &[String], reps: usize, losses: bool) -> anyhow::Result<()> {
    let set = PrimitiveSet::box_pushing();
    // 30: the test runs per situation until session 5; the batch's streams with 30 and with
    // 10 x REPS runs reproduce the batch's counts for `test_repeats` of 30 and 10 x REPS.
    let n = 30;
    let families: Vec<(String, usize, u64)> = vec![
        (format!("batch streams, {n} runs"), n, TAG_TEST),
        (format!("streams A, {n} runs"), n, 11 << 40),
        (format!("streams B, {n} runs"), n, 12 << 40),
        (format!("streams C, {n} runs"), n, 13 << 40),
        (format!("streams D, {reps} runs"), reps, 14 << 40),
        (format!("streams E, {reps} runs"), reps, 15 << 40),
        (format!("streams F, {reps} runs"), reps, 16 << 40),
        (format!("batch streams, {} runs", 10 * reps), 10 * reps, TAG_TEST),
        (format!("streams G, {} runs", 10 * reps), 10 * reps, 17 << 40),
    ];
    // Standard error of a situation's after - before mean steps, paired runs, per family;
    // situations where after is better (worse) by more than two standard errors.
    let mut se: Vec<Vec<f64>> = vec![Vec::new(); families.len()];
    let mut sig: Vec<(usize, usize)> = vec![(0, 0); families.len()];
    let mut counts: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); families.len()];
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let (mut before_ends, mut after_ends) = (Ends::default(), Ends::default());
    for dir in dirs {
        let dir = Path::new(dir);
        let (tree, sits) = load(dir)?;
        let after = learnt(dir)?;
        let mut c = base.clone();
        let header: Json =
            serde_json::from_str(&std::fs::read_to_string(dir.join("header.json"))?)?;
        c.run.seed = header["seed"].as_u64().unwrap_or(1);
        let by = by_terminal(&c);
        let d = Driver::gprl(&tree, &set, &by);
        let init = QLearner::new(c.rl.params, learn::initial_tables(&c, &d));
        let mut line = format!("{}: seed {}", dir.display(), c.run.seed);
        for (k, (label, r, tag)) in families.iter().enumerate() {
            let rb = runs(&c, &d, &init, &sits, *r, *tag);
            let ra = runs(&c, &d, &after, &sits, *r, *tag);
            for (xb, xa) in rb.iter().zip(&ra) {
                let diff: Vec<f64> = xb.iter().zip(xa).map(|(b, a)| a.0 - b.0).collect();
                let (m, sd) = mean_sd(&diff);
                let e = sd / (diff.len() as f64).sqrt();
                se[k].push(e);
                sig[k].0 += usize::from(m < -2.0 * e);
                sig[k].1 += usize::from(m > 2.0 * e);
            }
            let (b, a) = (means(&rb), means(&ra));
            let (s, t) = better(&b, &a);
            counts[k].0.push(s as f64);
            counts[k].1.push(t as f64);
            line += &format!(" | {label}: {s} ({t})");
            if k == families.len() - 1 {
                for (i, (x, y)) in b.iter().zip(&a).enumerate() {
                    if rows.len() <= i {
                        rows.push(Vec::new());
                    }
                    rows[i].push(y.0 - x.0);
                }
            }
        }
        println!("{line}");
        if losses {
            let (mut b, mut a) = (Ends::default(), Ends::default());
            for (i, &scene) in sits.iter().enumerate() {
                for rep in 0..n {
                    let tag = TAG_TEST + (i * 100_000 + rep) as u64;
                    let wb = run(&c, &d, &init, &init, scene, tag, false);
                    let wa = run(&c, &d, &after, &init, scene, tag, false);
                    b.add(&wb);
                    before_ends.add(&wb);
                    a.add(&wa);
                    after_ends.add(&wa);
                }
            }
            b.print("before");
            a.print("after");
        }
    }
    println!("\nafter_better over {} runs, mean +- sd over seeds (by transitions):", dirs.len());
    for (k, (label, _, _)) in families.iter().enumerate() {
        let (m, sd) = mean_sd(&counts[k].0);
        let (mt, sdt) = mean_sd(&counts[k].1);
        let se = se[k].iter().sum::<f64>() / se[k].len() as f64;
        let (better, worse) = sig[k];
        println!(
            "  {label:24} {m:.1} +- {sd:.1}   ({mt:.1} +- {sdt:.1}); standard error of a situation's after - before steps {se:.2}; of all situations better by > 2 se {better}, worse {worse}"
        );
    }
    println!("after - before steps per situation ({} runs), mean +- sd over seeds:", 10 * reps);
    for (i, r) in rows.iter().enumerate() {
        let (m, sd) = mean_sd(r);
        let better = r.iter().filter(|&&x| x < 0.0).count();
        println!("  #{}: {m:+.2} +- {sd:.2}, after better in {better} of {}", i + 1, r.len());
    }
    if losses {
        before_ends.print("before");
        after_ends.print("after");
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: hoap_trace FILE.toml RUNDIR... [--trace K]");
    let base: RealConfig = toml::from_str(&std::fs::read_to_string(&args[1])?)?;
    base.validate().map_err(|e| anyhow::anyhow!(e))?;
    let mut dirs = Vec::new();
    let mut trace_k: Option<usize> = None;
    let mut trace_v = 0;
    let (mut retest_reps, mut losses) = (None, false);
    let mut it = args[2..].iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| anyhow::anyhow!("{a}: a value expected"));
        if a == "--trace" {
            trace_k = Some(value()?.parse()?);
        } else if a == "--variant" {
            trace_v = value()?.parse()?;
        } else if a == "--retest" {
            retest_reps = Some(value()?.parse()?);
        } else if a == "--losses" {
            losses = true;
        } else {
            dirs.push(a.clone());
        }
    }
    if retest_reps.is_some() || losses {
        return retest(&base, &dirs, retest_reps.unwrap_or(100), losses);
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
