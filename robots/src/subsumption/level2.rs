//! Level 2, path planning (seed 001 §3.4.1): tree GP of one central program that moves both
//! robots, over level 1's outputs. F = {IFLTE, PROG2, Data_req, IFV_hand, IFV_obj};
//! T = {D_hand, D_obj, Scan, MFe, MBe, MLe, MRe, MFh, MBh, MLh, MRh} plus `D_ho`, the
//! hand-object distance the eye derives from level 1's two distances (the paper's terminal
//! set gives level 2 only eye-centred distances; a comparison of those cannot tell whether
//! the hand got closer to the cylinder, which the fitness is about).
//!
//! Fitness (§3.4.1): the largest hand-cylinder distance (cm) over the generation's maps when
//! the hand has run out of steps (0 once it grips). The number of maps rises from 1 to 10
//! with the generations; the maps are drawn afresh every generation. The success rate
//! measures the whole task: the share of fresh maps in which the cylinder reaches the goal.

use evojit_engine::isa::Op;
use evojit_engine::tree::valued;
use evojit_engine::tree::{Function, FunctionKind, PrimitiveSet, Representation, Tree};
use evojit_engine::tree::{TreeObjective, TreeParams};
use evojit_sim::eyehand::Map;
use rayon::prelude::*;

use super::config::Level2Section;
use super::trial::{Levels, Trial};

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

/// Level 2's set (evolutionary subsumption).
pub fn subsumption_set() -> PrimitiveSet {
    set_with(&["D_hand", "D_obj", "D_ho"], Vec::new())
}

/// The direct baseline's set (§3.4.2: level 0 fixed, one GP does levels 1 and 2): the same
/// control functions plus arithmetic, over level 0's outputs.
pub fn direct_set() -> PrimitiveSet {
    let ops = [Op::Add, Op::Sub, Op::Mul, Op::Div];
    let extra = ops
        .iter()
        .map(|&op| Function { name: op.name().into(), arity: 2, kind: FunctionKind::Op(op) })
        .collect();
    set_with(&["W_hand", "D_hand", "W_obj", "D_obj"], extra)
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

/// How one trial ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// Hand-cylinder distance at the end (cm; 0 once gripped).
    pub distance_cm: f64,
    pub delivered: bool,
}

/// Runs `tree` on `map`: to the grip only (`stop_at_grip`, for fitness) or the whole task.
pub fn run(
    tree: &Tree,
    set: &PrimitiveSet,
    levels: Levels,
    map: Map,
    eye_factor: usize,
    stop_at_grip: bool,
) -> Outcome {
    let mut trial = Trial::new(map, levels, eye_factor, stop_at_grip);
    // Trees come from the engine's operators on this set, so they always check.
    let _ = valued::run_trial(tree, set, &mut trial, MAX_ACTIONS);
    Outcome { distance_cm: trial.distance_cm(), delivered: trial.delivered() }
}

/// §3.4.1's fitness on a generation's maps (trees in parallel, maps in order).
pub struct PlanObjective<'a> {
    pub levels: Levels<'a>,
    pub maps: &'a [Map],
    pub eye_factor: usize,
}

impl TreeObjective for PlanObjective<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        trees
            .par_iter()
            .map(|t| {
                self.maps
                    .iter()
                    .map(|&m| run(t, set, self.levels, m, self.eye_factor, true).distance_cm)
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}

/// Share of `maps` in which `tree` brings the cylinder to the goal (maps in parallel).
pub fn success_rate(
    tree: &Tree,
    set: &PrimitiveSet,
    levels: Levels,
    maps: &[Map],
    eye_factor: usize,
) -> f64 {
    let ok: usize = maps
        .par_iter()
        .map(|&m| usize::from(run(tree, set, levels, m, eye_factor, false).delivered))
        .sum();
    ok as f64 / maps.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use evojit_engine::tree::Node;
    use evojit_sim::eyehand::Map;
    use rand::SeedableRng;

    fn parse(set: &PrimitiveSet, s: &str) -> Tree {
        use evojit_engine::tree::primitives::HeadPrimitive;
        let nodes = s
            .split_whitespace()
            .map(|t| match set.resolve(t).unwrap_or_else(|| panic!("{t}")) {
                HeadPrimitive::Function(f) => Node::Func(f),
                HeadPrimitive::Terminal(k) => Node::Term(k),
            })
            .collect();
        Tree::new(nodes)
    }

    #[test]
    fn sets_are_valid_and_the_control_jit_refuses_them() {
        for s in [subsumption_set(), direct_set()] {
            s.validate().unwrap();
            assert!(s.is_valued());
        }
        let s = subsumption_set();
        let t = parse(&s, "PROG2 Scan MFh");
        assert!(evojit_engine::tree::control::check(&t, &s).is_err());
        assert!(valued::check(&t, &s).is_ok());
    }

    #[test]
    fn a_hill_climbing_program_beats_a_blind_one() {
        // Look; move the hand and look again; if the hand-object distance did not shrink,
        // turn the hand right.
        let s = subsumption_set();
        let climb = parse(&s, "PROG2 Scan IFLTE D_ho PROG2 MFh Data_req D_ho MRh Scan");
        let blind = parse(&s, "MFh");
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let maps: Vec<Map> = (0..40).map(|_| Map::random(&mut rng)).collect();
        let model = crate::subsumption::level1::tests_support::exact_model();
        let a = crate::subsumption::level1::Assessor::new(&model).unwrap();
        let l = Levels::Subsumption(&a);
        let mean = |t: &Tree| {
            maps.iter().map(|&m| run(t, &s, l, m, 3, true).distance_cm).sum::<f64>() / 40.0
        };
        let (c, b) = (mean(&climb), mean(&blind));
        assert!(c < 0.8 * b, "climbing {c:.1} cm vs blind {b:.1} cm");
        let grips = |t: &Tree| {
            maps.iter().filter(|&&m| run(t, &s, l, m, 3, true).distance_cm == 0.0).count()
        };
        assert!(grips(&climb) > grips(&blind), "{} vs {}", grips(&climb), grips(&blind));
    }
}
