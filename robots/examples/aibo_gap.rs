//! Where GP+RL's extra steps after learning go, against RL+RL on the same starts and noise
//! (docs/gprl.md, session 6 diagnosis). For finished `aibo` run directories it replays
//! every greedy test run of both methods with their learnt tables (the streams of the
//! experiment's own test, so the mean steps match `summary.json`, which it checks) and
//! counts, per method and situation: decisions and the actions the deviation rule
//! repeated, the real actions taken, the steps before the box is first held (approach),
//! while it is held (carry) and after it was first held but is not (recover), box losses.
//! For GP+RL also: decisions in a (node, state) row the 4000 learning steps never changed
//! (still the initial values, so the preferred action), decisions on the preferred
//! column, and decisions where RL+RL's learnt choice in the same real state is not one of
//! the node's selectable actions (001 Table 1), a proxy for a detour the program's
//! structure forces and no table can undo.
//!
//! `cargo run --release -p evojit-robots --example aibo_gap -- FILE.toml RUN_DIR... [--trace K]`

use evojit_engine::rl::QLearner;
use evojit_engine::tree::{PrimitiveSet, Tree, TreeModel};
use evojit_robots::boxpush::gp::stream;
use evojit_robots::boxpush::learn::{self, DQ_BINS, Driver, StepView};
use evojit_robots::boxpush::real_config::RealConfig;
use evojit_sim::boxpush::{Scene, Seen};

/// The experiment's test-stream tag (`real_family::TAG_TEST`); checked by the steps match.
const TAG_TEST: u64 = 3 << 40;

/// One step of a replayed run.
struct Step {
    state: usize,
    node: usize,
    col: usize,
    action: usize,
    repeated: bool,
    held: bool,
    untouched: bool,
    valued: bool,
    rlrl_choice: usize,
    term: usize,
    box_goal: f64,
    goal_lost: bool,
}

/// A replayed run: the library's greedy episode, observed.
struct Replay<'a> {
    driver: &'a Driver<'a>,
    steps: Vec<Step>,
    reached: bool,
    lost_box: usize,
}

/// Sums over runs of one method on one situation.
#[derive(Default, Clone)]
struct Tally {
    runs: f64,
    counted: f64,
    ok: f64,
    ok_steps: f64,
    decisions: f64,
    repeats: f64,
    actions: [f64; 6],
    approach: f64,
    carry: f64,
    recover: f64,
    lost_box: f64,
    untouched: f64,
    preferred: f64,
    unselectable: f64,
    agree: f64,
    /// Carry phase: actions, decisions whose RL+RL choice is unselectable, box-goal distance
    /// when the box was first held.
    carry_actions: [f64; 6],
    carry_unsel: f64,
    carry_dec: f64,
    hold_dist: f64,
    held_runs: f64,
    /// Unselectable decisions by the node's terminal (F, L, R) and RL+RL's choice.
    unsel_by: [[f64; 6]; 3],
    /// Rows whose best value is at least 1e-3 (the goal's reward has reached them).
    valued: f64,
    /// Carry steps with the goal out of view.
    carry_goal_lost: f64,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        let f = |a: &mut f64, b: f64| *a += b;
        f(&mut self.runs, o.runs);
        f(&mut self.counted, o.counted);
        f(&mut self.ok, o.ok);
        f(&mut self.ok_steps, o.ok_steps);
        f(&mut self.decisions, o.decisions);
        f(&mut self.repeats, o.repeats);
        for k in 0..6 {
            self.actions[k] += o.actions[k];
        }
        f(&mut self.approach, o.approach);
        f(&mut self.carry, o.carry);
        f(&mut self.recover, o.recover);
        f(&mut self.lost_box, o.lost_box);
        f(&mut self.untouched, o.untouched);
        f(&mut self.preferred, o.preferred);
        f(&mut self.unselectable, o.unselectable);
        f(&mut self.agree, o.agree);
        for k in 0..6 {
            self.carry_actions[k] += o.carry_actions[k];
            for t in 0..3 {
                self.unsel_by[t][k] += o.unsel_by[t][k];
            }
        }
        f(&mut self.carry_unsel, o.carry_unsel);
        f(&mut self.carry_dec, o.carry_dec);
        f(&mut self.hold_dist, o.hold_dist);
        f(&mut self.held_runs, o.held_runs);
        f(&mut self.valued, o.valued);
        f(&mut self.carry_goal_lost, o.carry_goal_lost);
    }
}

fn tally(w: &Replay, max: usize) -> Tally {
    let mut t = Tally { runs: 1.0, ..Tally::default() };
    let n = w.steps.len();
    t.counted = if w.reached { n } else { max } as f64;
    t.ok = f64::from(u8::from(w.reached));
    t.ok_steps = if w.reached { n as f64 } else { 0.0 };
    t.lost_box = w.lost_box as f64;
    let mut held_once = false;
    for st in &w.steps {
        t.actions[st.action] += 1.0;
        if st.held && !held_once {
            t.hold_dist += st.box_goal;
            t.held_runs += 1.0;
        }
        held_once |= st.held;
        if st.held {
            t.carry += 1.0;
            t.carry_actions[st.action] += 1.0;
            t.carry_goal_lost += f64::from(u8::from(st.goal_lost));
        } else if held_once {
            t.recover += 1.0;
        } else {
            t.approach += 1.0;
        }
        if st.repeated {
            t.repeats += 1.0;
            continue;
        }
        t.decisions += 1.0;
        t.untouched += f64::from(u8::from(st.untouched));
        t.preferred += f64::from(u8::from(st.col == 0));
        let cols = &w.driver.columns[w.driver.node_table[st.node]];
        let unsel = !cols.contains(&st.rlrl_choice);
        t.unselectable += f64::from(u8::from(unsel));
        t.valued += f64::from(u8::from(st.valued));
        if unsel {
            t.unsel_by[st.term][st.rlrl_choice] += 1.0;
        }
        if st.held {
            t.carry_dec += 1.0;
            t.carry_unsel += f64::from(u8::from(unsel));
        }
        t.agree += f64::from(u8::from(st.action == st.rlrl_choice));
    }
    t
}

/// The experiment's greedy test run of `learner` from `scene` on stream `tag`
/// (`learn::episode` itself), recording every step.
#[allow(clippy::too_many_arguments)]
fn replay<'a>(
    cfg: &RealConfig,
    driver: &'a Driver<'a>,
    learner: &QLearner,
    init: &QLearner,
    rlrl: &QLearner,
    scene: Scene,
    seed: u64,
    tag: u64,
) -> Replay<'a> {
    let row = |l: &QLearner, t: usize, s: usize| {
        let tb = &l.tables[t];
        tb.q[s * tb.actions..(s + 1) * tb.actions].to_vec()
    };
    let mut steps = Vec::new();
    let mut observe = |v: &StepView| {
        let (t, s) = (v.table, v.state);
        let lost = |x: Seen| matches!(x, Seen::Lost { .. });
        steps.push(Step {
            state: s,
            node: v.node,
            col: v.column,
            action: v.action,
            repeated: !v.fresh,
            held: v.robot.held(),
            untouched: row(learner, t, s) == row(init, t, s),
            valued: learner.best(t, s).1 >= 1e-3,
            rlrl_choice: rlrl.best(0, s).0,
            term: v.terminal,
            box_goal: v.robot.scene.box_at.minus(v.robot.scene.goal).norm(),
            goal_lost: lost(v.robot.goal_seen()),
        });
    };
    let mut l = learner.clone();
    let mut rng = stream(seed, tag);
    let (e, _, _) = learn::episode_observed(
        cfg,
        driver,
        &mut l,
        scene,
        &mut rng,
        None,
        &mut [0; DQ_BINS],
        &mut observe,
    );
    Replay { driver, steps, reached: e.reached, lost_box: e.lost_box }
}

fn by_terminal(c: &RealConfig) -> Vec<Vec<usize>> {
    let p = &c.robot.params;
    let ids = |v: &[String]| v.iter().filter_map(|a| p.action(a)).collect::<Vec<_>>();
    vec![ids(&c.nodes.move_forward), ids(&c.nodes.turn_left), ids(&c.nodes.turn_right)]
}

fn print_trace(cfg: &RealConfig, tree: Option<&Tree>, name: &str, w: &Replay) {
    let p = &cfg.robot.params;
    let bands: Vec<&str> = cfg.robot.box_bands.iter().map(String::as_str).collect();
    let goals = p.goal_view.classes();
    println!("    {name}: {} steps, reached {}", w.steps.len(), w.reached);
    for (k, st) in w.steps.iter().enumerate() {
        let b = p.box_view.name(st.state / goals, &bands);
        let g = p.goal_view.name(st.state % goals, &bands);
        let node = match tree {
            Some(_) => format!("n{:<3} {}", st.node, ["F", "L", "R"][st.term]),
            None => String::new(),
        };
        println!(
            "      {:>2} box {b:<20} goal {g:<14} {node:<7} -> {:<13}{}{}{}",
            k + 1,
            p.actions[st.action].name,
            if st.repeated { " rep" } else { "" },
            if st.held { " held" } else { "" },
            if tree.is_some() && st.untouched && !st.repeated { " untouched" } else { "" },
        );
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() >= 3, "usage: aibo_gap FILE.toml RUN_DIR... [--trace K]");
    let cfg: RealConfig = toml::from_str(&std::fs::read_to_string(&args[1])?)?;
    let mut dirs = Vec::new();
    let mut trace: Option<usize> = None;
    let mut random = 0usize;
    let mut it = args[2..].iter();
    while let Some(a) = it.next() {
        if a == "--trace" {
            trace = Some(it.next().map_or(Ok(0), |s| s.parse())?);
        } else if a == "--random" {
            random = it.next().map_or(Ok(0), |s| s.parse())?;
        } else {
            dirs.push(std::path::PathBuf::from(a));
        }
    }
    let set = PrimitiveSet::box_pushing();
    let max = cfg.robot.max_steps;
    let n = cfg.situations.test_repeats;
    let mut rows: Vec<[Tally; 2]> =
        vec![[Tally::default(), Tally::default()]; cfg.situations.count];
    let mut mismatches = 0;
    let mut rand_rows = [Tally::default(), Tally::default()];
    let mut rand_better = [0usize; 3];
    for dir in &dirs {
        let mut c = cfg.clone();
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
        c.run.seed = summary["seed"].as_u64().unwrap_or(1);
        let (_, tree) = TreeModel::load(&dir.join("model.json"))?;
        let tables: Vec<(String, QLearner)> =
            serde_json::from_str(&std::fs::read_to_string(dir.join("tables.json"))?)?;
        let ck: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoint.json"))?)?;
        let sits: Vec<Scene> = serde_json::from_value(ck["state"]["situations"].clone())?;
        let get = |name: &str| tables.iter().find(|t| t.0 == name).map(|t| &t.1);
        let (Some(gl), Some(rl)) = (get("gprl"), get("rlrl")) else {
            anyhow::bail!("{}: tables.json needs gprl and rlrl", dir.display());
        };
        let dg = Driver::gprl(&tree, &set, &by_terminal(&c));
        let dr = Driver::table(c.robot.params.actions.len());
        let ig = QLearner::new(c.rl.params, learn::initial_tables(&c, &dg));
        let ir = rl.clone();
        println!("{}: seed {}, program {} nodes", dir.display(), c.run.seed, tree.len());
        for (i, s) in sits.iter().enumerate() {
            for (m, (name, d, l, init)) in
                [("gprl", &dg, gl, &ig), ("rlrl", &dr, rl, &ir)].into_iter().enumerate()
            {
                let mut sum = Tally::default();
                for rep in 0..n {
                    let tag = TAG_TEST + (i * 100_000 + rep) as u64;
                    let w = replay(&c, d, l, init, rl, *s, c.run.seed, tag);
                    sum.add(&tally(&w, max));
                    if trace == Some(i) && rep == 0 {
                        print_trace(&c, (m == 0).then_some(&tree), name, &w);
                    }
                }
                let want = summary["table"][i][name]["after"]["steps"].as_f64().unwrap_or(-1.0);
                if (sum.counted / n as f64 - want).abs() > 1e-9 {
                    mismatches += 1;
                    println!(
                        "  situation {i} {name}: replay {} != summary {want}",
                        sum.counted / n as f64
                    );
                }
                rows[i][m].add(&sum);
            }
        }
        // Fresh random starts (their own stream), 5 runs each, the same noise per method.
        let mut rng = stream(c.run.seed, 0xABCD << 32);
        for k in 0..random {
            let s = learn::draw_start(&c, &mut rng);
            let mut both = [Tally::default(), Tally::default()];
            for (m, (d, l, init)) in [(&dg, gl, &ig), (&dr, rl, &ir)].into_iter().enumerate() {
                for rep in 0..5 {
                    let tag = (0xABCE << 32) + (k * 10 + rep) as u64;
                    let w = replay(&c, d, l, init, rl, s, c.run.seed, tag);
                    both[m].add(&tally(&w, max));
                }
            }
            rand_rows[0].add(&both[0]);
            rand_rows[1].add(&both[1]);
            let (g, r) = (both[0].counted, both[1].counted);
            rand_better[usize::from(g > r) + 2 * usize::from(g == r)] += 1;
        }
    }
    println!("replays that did not match summary.json: {mismatches}");
    let names = cfg.robot.params.actions.iter().map(|a| a.name.clone()).collect::<Vec<_>>();
    println!("per run, mean over the runs of {} seeds; actions: {}", dirs.len(), names.join(" "));
    println!(
        "{:>2} {:>6} | {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>4} | {:>6} {:>6} {:>6} {:>6} | actions",
        "#",
        "method",
        "steps",
        "succ",
        "dec",
        "rep",
        "appr",
        "carry",
        "recov",
        "untch",
        "pref",
        "unsel",
        "agree"
    );
    let mut total = [Tally::default(), Tally::default()];
    let line = |k: String, m: usize, t: &Tally| {
        let r = t.runs.max(1.0);
        let d = t.decisions.max(1.0);
        let acts: Vec<String> = t.actions.iter().map(|a| format!("{:.1}", a / r)).collect();
        println!(
            "{k:>2} {:>6} | {:>5.1} {:>5.2} {:>5.1} {:>5.1} {:>5.1} {:>5.1} {:>5.1} | {:>6.3} {:>6.3} {:>6.3} {:>6.3} | {}",
            ["gprl", "rlrl"][m],
            t.counted / r,
            t.ok / r,
            t.decisions / r,
            t.repeats / r,
            t.approach / r,
            t.carry / r,
            t.recover / r,
            t.untouched / d,
            t.preferred / d,
            t.unselectable / d,
            t.agree / d,
            acts.join(" ")
        );
    };
    for (i, row) in rows.iter().enumerate() {
        for m in 0..2 {
            line(i.to_string(), m, &row[m]);
            total[m].add(&row[m]);
        }
    }
    for (m, t) in total.iter().enumerate() {
        line("all".into(), m, t);
    }
    for (m, t) in total.iter().enumerate() {
        let r = t.runs.max(1.0);
        let acts: Vec<String> = t.carry_actions.iter().map(|a| format!("{:.2}", a / r)).collect();
        println!(
            "{}: carry actions per run {}, {:.2} of them with the goal lost; carry decisions {:.1} per run, RL+RL's choice unselectable in {:.3}; box-goal distance at first hold {:.3} m ({} runs); decisions in rows valued >= 1e-3: {:.3}",
            ["gprl", "rlrl"][m],
            acts.join(" "),
            t.carry_goal_lost / r,
            t.carry_dec / r,
            t.carry_unsel / t.carry_dec.max(1.0),
            t.hold_dist / t.held_runs.max(1.0),
            t.held_runs,
            t.valued / t.decisions.max(1.0)
        );
    }
    if random > 0 {
        for (m, t) in rand_rows.iter().enumerate() {
            line("rnd".into(), m, t);
        }
        println!(
            "random starts: GP+RL fewer steps on {}, RL+RL on {}, equal {}",
            rand_better[0], rand_better[1], rand_better[2]
        );
    }
    let t = &total[0];
    for (k, term) in ["move_forward", "turn_left", "turn_right"].iter().enumerate() {
        let v: Vec<String> = names
            .iter()
            .zip(t.unsel_by[k])
            .map(|(a, c)| format!("{a} {:.2}", c / t.runs.max(1.0)))
            .collect();
        println!("gprl {term} nodes, RL+RL's unselectable choice per run: {}", v.join(", "));
    }
    Ok(())
}
