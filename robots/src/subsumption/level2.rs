//! Level 2, path planning (seed 001 §3.4.1): tree GP of one central program that moves both
//! robots, over level 1's outputs. F = {IFLTE, PROG2, Data_req, IFV_hand, IFV_obj};
//! T = {D_hand, D_obj, Scan, MFe, MBe, MLe, MRe, MFh, MBh, MLh, MRh} plus `D_ho`, the
//! hand-object distance the eye derives from level 1's two distances (the paper's terminal
//! set gives level 2 only eye-centred distances; a comparison of those cannot tell whether
//! the hand got closer to the cylinder, which the fitness is about).
//!
//! With the heading rule ([`Rules::heading`]) level 2 also gets `IFL_ho` and `IFR_ho`:
//! branches on whether the object lies more than half a turn left (right) of the hand's
//! heading, as the eye assesses it from the gripper's colour and level 1's distances.
//!
//! Fitness (§3.4.1): the largest hand-cylinder distance (cm) over the generation's maps when
//! the hand has run out of steps (0 once it grips); [`Aggregate::Mean`] takes the mean
//! over the maps instead (a gradient while no program reaches the cylinder on every map).
//! With `deliver` a trial runs the whole task and its distance adds the cylinder's
//! remaining distance to the goal area (0 once delivered), so that selection also sees
//! the carrying, which the success rate measures and the reach alone does not. The number of maps rises from 1 to 10
//! with the generations; the maps are drawn afresh every generation. The success rate
//! measures the whole task: the share of fresh maps in which the cylinder reaches the goal.

use evojit_engine::isa::Op;
use evojit_engine::tree::valued::Prepared;
use evojit_engine::tree::{Function, FunctionKind, PrimitiveSet, Representation, Tree};
use evojit_engine::tree::{TreeObjective, TreeParams};
use evojit_sim::eyehand::Map;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};
use std::sync::Mutex;

use super::config::Level2Section;
use super::trial::{Levels, Rules, Trial};

/// Safety cap on actions per trial (the world's step limits end trials long before).
const MAX_ACTIONS: usize = 100_000;

const ACTIONS: [&str; 9] = ["Scan", "MFe", "MBe", "MLe", "MRe", "MFh", "MBh", "MLh", "MRh"];

fn control_functions() -> Vec<Function> {
    let f = |name: &str, arity, kind| Function { name: name.into(), arity, kind };
    vec![
        f("IFLTE", 4, FunctionKind::IfLte),
        f("PROG2", 2, FunctionKind::Seq),
        f("Data_req", 1, FunctionKind::Effect),
        f("IFV_hand", 2, FunctionKind::Branch),
        f("IFV_obj", 2, FunctionKind::Branch),
    ]
}

/// The bearing branches of the heading rule (sensors 2 and 3).
fn heading_functions() -> Vec<Function> {
    let f = |name: &str| Function { name: name.into(), arity: 2, kind: FunctionKind::Branch };
    vec![f("IFL_ho"), f("IFR_ho")]
}

fn set_with(readings: &[&str], extra: Vec<Function>) -> PrimitiveSet {
    let mut functions = control_functions();
    functions.extend(extra);
    PrimitiveSet {
        representation: Representation::Control,
        functions,
        terminals: readings.iter().chain(ACTIONS.iter()).map(|s| s.to_string()).collect(),
        constants: Vec::new(),
        head: Vec::new(),
    }
}

/// Level 2's set (evolutionary subsumption); `heading`: with `IFL_ho` and `IFR_ho`.
pub fn subsumption_set(heading: bool) -> PrimitiveSet {
    set_with(&["D_hand", "D_obj", "D_ho"], if heading { heading_functions() } else { Vec::new() })
}

/// The direct baseline's set (§3.4.2: level 0 fixed, one GP does levels 1 and 2): the same
/// control functions plus arithmetic, over level 0's outputs (`heading`: also the
/// gripper's `W_grip`, `D_grip`, from which a program would have to compute the bearing).
pub fn direct_set(heading: bool) -> PrimitiveSet {
    let ops = [Op::Add, Op::Sub, Op::Mul, Op::Div];
    let extra = ops
        .iter()
        .map(|&op| Function { name: op.name().into(), arity: 2, kind: FunctionKind::Op(op) })
        .collect();
    let readings = ["W_hand", "D_hand", "W_obj", "D_obj", "W_grip", "D_grip"];
    set_with(&readings[..if heading { 6 } else { 4 }], extra)
}

/// How a program's distances on the generation's maps make its fitness.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aggregate {
    /// §3.4.1: the largest.
    Max,
    /// The mean.
    Mean,
}

impl Aggregate {
    fn of(self, distances: impl Iterator<Item = f64>, n: usize) -> f64 {
        match self {
            Aggregate::Max => distances.fold(0.0, f64::max),
            Aggregate::Mean => distances.sum::<f64>() / n.max(1) as f64,
        }
    }
}

/// The GP parameters of level 2 (and of the direct baseline).
pub fn params(l2: &Level2Section) -> TreeParams {
    let mut p = TreeParams {
        population: l2.population,
        tournament_size: l2.tournament,
        elitism: ((l2.population as f64 * l2.elite).round() as usize).min(l2.population - 1),
        init_min_depth: 2,
        init_max_depth: 6,
        ..TreeParams::default()
    };
    p.operators.crossover_rate = l2.crossover;
    p.operators.mutation_rate = l2.mutation;
    p.operators.limits.max_depth = l2.max_depth;
    p.operators.limits.max_size = l2.max_size;
    p
}

/// A program from its prefix text (`(PROG2 Scan MFh)` or `PROG2 Scan MFh`: parentheses
/// are ignored, the arities give the shape), checked against `set`.
pub fn parse(set: &PrimitiveSet, text: &str) -> anyhow::Result<Tree> {
    use evojit_engine::tree::Node;
    use evojit_engine::tree::primitives::HeadPrimitive;
    let nodes = text
        .replace(['(', ')'], " ")
        .split_whitespace()
        .map(|t| match set.resolve(t) {
            Some(HeadPrimitive::Function(f)) => Ok(Node::Func(f)),
            Some(HeadPrimitive::Terminal(k)) => Ok(Node::Term(k)),
            None => Err(anyhow::anyhow!("{t}: not a primitive of the set")),
        })
        .collect::<anyhow::Result<_>>()?;
    let tree = Tree::new(nodes);
    tree.check(set).map_err(|e| anyhow::anyhow!("{text}: {e}"))?;
    Ok(tree)
}

/// How one trial ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Hand-cylinder distance at the end (cm; 0 once gripped).
    pub distance_cm: f64,
    pub delivered: bool,
    /// Distance (cm) from the cylinder to the edge of the goal area at the end (0 when
    /// delivered).
    pub goal_cm: f64,
}

impl Outcome {
    /// The trial's distance for fitness: the reach's, plus the carry's with `deliver`.
    pub fn fitness_cm(&self, deliver: bool) -> f64 {
        if deliver { self.distance_cm + self.goal_cm } else { self.distance_cm }
    }
}

/// Runs `tree` on `map`: to the grip only (`stop_at_grip`, for fitness) or the whole task.
pub fn run(
    tree: &Tree,
    set: &PrimitiveSet,
    levels: Levels,
    map: Map,
    rules: Rules,
    stop_at_grip: bool,
) -> Outcome {
    match Prepared::new(tree, set) {
        Ok(p) => run_prepared(&p, levels, map, rules, stop_at_grip),
        // Trees come from the engine's operators on this set, so they always check; a tree
        // that does not is a program that does nothing.
        Err(_) => Trial::new(map, levels, rules, stop_at_grip).outcome(),
    }
}

/// [`run`] with the program prepared once for all its maps.
pub fn run_prepared(
    program: &Prepared,
    levels: Levels,
    map: Map,
    rules: Rules,
    stop_at_grip: bool,
) -> Outcome {
    let mut trial = Trial::new(map, levels, rules, stop_at_grip);
    program.run(&mut trial, MAX_ACTIONS);
    trial.outcome()
}

impl Trial<'_> {
    /// How the trial ended.
    pub fn outcome(&self) -> Outcome {
        Outcome {
            distance_cm: self.distance_cm(),
            delivered: self.delivered(),
            goal_cm: if self.delivered() { 0.0 } else { self.goal_cm() },
        }
    }
}

/// §3.4.1's fitness on a generation's maps (trees in parallel, maps in order).
///
/// A fitness is a function of the program and the maps alone, so a program the generation
/// holds several times (copies, children equal to a parent, the elite re-scored) is run
/// once: the objective remembers every program it scored on its maps.
pub struct PlanObjective<'a> {
    pub levels: Levels<'a>,
    pub maps: &'a [Map],
    pub rules: Rules,
    pub aggregate: Aggregate,
    /// Run the whole task and count the carry too (see the module doc).
    pub deliver: bool,
    scored: Mutex<HashMap<Tree, f64>>,
}

impl<'a> PlanObjective<'a> {
    pub fn new(
        levels: Levels<'a>,
        maps: &'a [Map],
        rules: Rules,
        aggregate: Aggregate,
        deliver: bool,
    ) -> PlanObjective<'a> {
        PlanObjective { levels, maps, rules, aggregate, deliver, scored: Mutex::default() }
    }

    fn fitness(&self, tree: &Tree, set: &PrimitiveSet) -> f64 {
        let Ok(p) = Prepared::new(tree, set) else {
            return f64::INFINITY;
        };
        let d = self.maps.iter().map(|&m| {
            run_prepared(&p, self.levels, m, self.rules, !self.deliver).fitness_cm(self.deliver)
        });
        self.aggregate.of(d, self.maps.len())
    }
}

impl TreeObjective for PlanObjective<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        // The first occurrence of each program not scored before.
        let fresh: Vec<&Tree> = {
            let known = self.scored.lock().expect("no panics while scoring");
            let mut first: HashSet<&Tree> = HashSet::new();
            trees.iter().filter(|&&t| !known.contains_key(t) && first.insert(t)).copied().collect()
        };
        let errors: Vec<f64> = fresh.par_iter().map(|t| self.fitness(t, set)).collect();
        let mut scored = self.scored.lock().expect("no panics while scoring");
        for (t, &e) in fresh.iter().zip(&errors) {
            scored.insert((*t).clone(), e);
        }
        trees.iter().map(|t| scored[*t]).collect()
    }
}

/// Share of `maps` in which `tree` brings the cylinder to the goal (maps in parallel).
pub fn success_rate(
    tree: &Tree,
    set: &PrimitiveSet,
    levels: Levels,
    maps: &[Map],
    rules: Rules,
) -> f64 {
    let Ok(p) = Prepared::new(tree, set) else {
        return 0.0;
    };
    let ok: usize = maps
        .par_iter()
        .map(|&m| usize::from(run_prepared(&p, levels, m, rules, false).delivered))
        .sum();
    ok as f64 / maps.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use evojit_sim::eyehand::Map;
    use rand::SeedableRng;

    fn parse(set: &PrimitiveSet, s: &str) -> Tree {
        super::parse(set, s).unwrap()
    }

    #[test]
    fn sets_are_valid_and_the_control_jit_refuses_them() {
        for s in
            [subsumption_set(false), subsumption_set(true), direct_set(false), direct_set(true)]
        {
            s.validate().unwrap();
            assert!(s.is_valued());
        }
        let s = subsumption_set(false);
        let t = parse(&s, "PROG2 Scan MFh");
        assert!(evojit_engine::tree::control::check(&t, &s).is_err());
        assert!(evojit_engine::tree::valued::check(&t, &s).is_ok());
    }

    #[test]
    fn a_hill_climbing_program_beats_a_blind_one() {
        // Look; move the hand and look again; if the hand-object distance did not shrink,
        // turn the hand right.
        let s = subsumption_set(false);
        let climb = parse(&s, "PROG2 Scan IFLTE D_ho PROG2 MFh Data_req D_ho MRh Scan");
        let blind = parse(&s, "MFh");
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let maps: Vec<Map> = (0..40).map(|_| Map::random(&mut rng)).collect();
        let model = crate::subsumption::level1::handwritten_model();
        let a = crate::subsumption::level1::Assessor::new(&model).unwrap();
        let l = Levels::Subsumption(&a);
        let mean = |t: &Tree| {
            maps.iter().map(|&m| run(t, &s, l, m, Rules::default(), true).distance_cm).sum::<f64>()
                / 40.0
        };
        let (c, b) = (mean(&climb), mean(&blind));
        assert!(c < 0.8 * b, "climbing {c:.1} cm vs blind {b:.1} cm");
        let grips = |t: &Tree| {
            maps.iter()
                .filter(|&&m| run(t, &s, l, m, Rules::default(), true).distance_cm == 0.0)
                .count()
        };
        assert!(grips(&climb) > grips(&blind), "{} vs {}", grips(&climb), grips(&blind));
    }
}
