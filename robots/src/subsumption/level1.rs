//! Level 1, distance assessing (seed 001 §3.3.2, equation 1): symbolic regression with the
//! engine's tree GP of the eye-hand and eye-object distances (cm) from level 0's six outputs.
//! Each generation is scored on `maps` random maps drawn afresh (kept within the
//! generation), the fitness being the mean absolute error on them (Fig. 10).
//!
//! Maps: random poses of the eye, the hand and the cylinder, kept only when the eye sees
//! both (a distance of something out of view has no value to regress; level 1 reports it as
//! invalid). The goal post has the cylinder's radius, so the object tree assesses the goal's
//! distance too once the hand holds the cylinder.
//!
//! Validity (`V_hand`, `V_obj`): in view, and an assessed distance in (0, 150] cm (the
//! arena's diagonal is 141 cm), so that a wild assessment is not trusted.

use evojit_engine::cases::Cases;
use evojit_engine::fitness::FitnessSpec;
use evojit_engine::isa::Op;
use evojit_engine::tree::{
    ExprObjective, PrimitiveSet, Tree, TreeEvaluator, TreeEvolution, TreeObjective, TreeParams,
};
use evojit_sim::eyehand::{Colour, EyeHand, Map};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::formula::Formula;
use super::level0::{INPUTS, Percept};

/// Largest distance (cm) level 1 reports as valid.
pub const MAX_VALID_CM: f32 = 150.0;

/// The regression's primitive set: + − × ÷ over the six inputs and a few constants.
pub fn primitive_set() -> PrimitiveSet {
    PrimitiveSet::expression(
        &[Op::Add, Op::Sub, Op::Mul, Op::Div],
        INPUTS.iter().map(|s| s.to_string()).collect(),
        vec![0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0],
    )
}

/// Level 1's result: one tree per assessed distance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Level1Model {
    pub hand: Tree,
    pub obj: Tree,
}

/// Equation (1)'s outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Assessed {
    pub dis_hand: f32,
    pub v_hand: bool,
    pub dis_obj: f32,
    pub v_obj: bool,
}

/// A [`Level1Model`] ready to evaluate (its trees as [`Formula`]s: level 2 assesses every
/// picture).
#[derive(Clone, Debug)]
pub struct Assessor {
    hand: Formula,
    obj: Formula,
}

impl Assessor {
    pub fn new(model: &Level1Model) -> anyhow::Result<Assessor> {
        let set = primitive_set();
        Ok(Assessor {
            hand: Formula::new(&model.hand, &set)?,
            obj: Formula::new(&model.obj, &set)?,
        })
    }

    /// Equation (1) on one percept. A distance of something not in view is not valid
    /// whatever the tree says, so its tree is not run (the distance is reported as 0).
    pub fn assess(&self, p: &Percept) -> Assessed {
        self.assess_recalling(p, &mut Recall::default())
    }

    /// [`Assessor::assess`], taking a formula's value from `recall` when the inputs it reads
    /// are those of its last evaluation there (a trial's successive pictures often differ
    /// only in what one of the two trees does not read, e.g. the hand moved and the eye
    /// did not: the object's width and offset are the same).
    pub fn assess_recalling(&self, p: &Percept, recall: &mut Recall) -> Assessed {
        let x = p.inputs();
        let ok = |d: f32| d > 0.0 && d <= MAX_VALID_CM;
        let dis_hand = if p.b_hand { recall.eval(0, &self.hand, &x) } else { 0.0 };
        let dis_obj = if p.b_obj { recall.eval(1, &self.obj, &x) } else { 0.0 };
        Assessed {
            dis_hand,
            v_hand: p.b_hand && ok(dis_hand),
            dis_obj,
            v_obj: p.b_obj && ok(dis_obj),
        }
    }
}

/// The last value of each of an [`Assessor`]'s two formulas and the inputs (as bits) it
/// read, for [`Assessor::assess_recalling`]; one per trial.
#[derive(Clone, Copy, Debug, Default)]
pub struct Recall {
    last: [Option<([u32; 6], f32)>; 2],
}

impl Recall {
    /// Formula `slot`'s value on `x`, remembered or computed.
    fn eval(&mut self, slot: usize, f: &Formula, x: &[f32; 6]) -> f32 {
        let reads = f.reads();
        let key: [u32; 6] =
            std::array::from_fn(|k| if reads >> k & 1 == 1 { x[k].to_bits() } else { 0 });
        match self.last[slot] {
            Some((seen, v)) if seen == key => v,
            _ => {
                let v = f.eval(x);
                self.last[slot] = Some((key, v));
                v
            }
        }
    }
}

/// Draws `n` maps in which the eye sees the hand and the cylinder: level 0's inputs and
/// the true distances (cm) eye-hand and eye-cylinder.
pub fn training_cases(rng: &mut Xoshiro256PlusPlus, n: usize) -> (Cases<f32>, Cases<f32>) {
    let mut rows = Vec::with_capacity(n);
    let (mut hand, mut obj) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while rows.len() < n {
        let w = EyeHand::new(Map::random(rng));
        let p = Percept::of_blobs(&w.blobs(), Colour::Cylinder, w.camera.pixels);
        if p.b_hand && p.b_obj {
            rows.push(p.inputs());
            let e = w.eye.position();
            hand.push((100.0 * e.distance(w.hand.position())) as f32);
            obj.push((100.0 * e.distance(w.cylinder)) as f32);
        }
    }
    let columns: Vec<Vec<f32>> = (0..6).map(|k| rows.iter().map(|r| r[k]).collect()).collect();
    let make = |y: Vec<f32>| Cases::new(columns.clone(), y).expect("equal columns");
    (make(hand), make(obj))
}

/// Mean absolute error (cm) of trees on cases.
struct MeanError<'a> {
    inner: ExprObjective<'a>,
    n: f64,
}

impl TreeObjective for MeanError<'_> {
    fn errors(&self, set: &PrimitiveSet, trees: &[&Tree]) -> Vec<f64> {
        self.inner.errors(set, trees).into_iter().map(|e| e / self.n).collect()
    }
}

/// Re-scores, on this generation's cases, the members a generation left in place (the
/// elite), whose errors were measured on the previous generation's maps.
pub fn rescore_unchanged(evo: &mut TreeEvolution, before: &[Tree], objective: &dyn TreeObjective) {
    let slots: Vec<usize> = (0..before.len()).filter(|&i| evo.population[i] == before[i]).collect();
    let trees: Vec<&Tree> = slots.iter().map(|&i| &evo.population[i]).collect();
    let errors = objective.errors(&evo.set, &trees);
    for (i, e) in slots.into_iter().zip(errors) {
        evo.errors[i] = e;
    }
}

/// The two regressions of level 1 and their maps' generator.
pub struct Level1 {
    pub hand: TreeEvolution,
    pub obj: TreeEvolution,
    pub maps: Xoshiro256PlusPlus,
}

/// One generation's best errors (cm): eye-hand, eye-object.
pub type Best = [f64; 2];

impl Level1 {
    pub fn params(population: usize) -> TreeParams {
        let mut p = TreeParams { population, elitism: population / 10, ..TreeParams::default() };
        p.operators.limits.max_size = 60;
        p.operators.limits.max_depth = 8;
        p
    }

    /// Generation 0: random populations scored on the first maps.
    pub fn new(
        population: usize,
        maps: usize,
        seed: u64,
        evaluator: &dyn TreeEvaluator,
    ) -> anyhow::Result<(Level1, Best)> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x1e7e_1000);
        let (ch, co) = training_cases(&mut rng, maps);
        let n = maps as f64;
        let oh = MeanError { inner: ExprObjective::new(evaluator, &ch, FitnessSpec::sae()), n };
        let oo = MeanError { inner: ExprObjective::new(evaluator, &co, FitnessSpec::sae()), n };
        let set = primitive_set();
        let hand = TreeEvolution::new(Level1::params(population), set.clone(), seed, &oh)?;
        let obj = TreeEvolution::new(Level1::params(population), set, seed ^ 0x0b1, &oo)?;
        let l = Level1 { hand, obj, maps: rng };
        let best = l.best();
        Ok((l, best))
    }

    /// One generation on `maps` fresh maps.
    pub fn step(&mut self, maps: usize, evaluator: &dyn TreeEvaluator) -> Best {
        let (ch, co) = training_cases(&mut self.maps, maps);
        let n = maps as f64;
        for (evo, cases) in [(&mut self.hand, &ch), (&mut self.obj, &co)] {
            let o =
                MeanError { inner: ExprObjective::new(evaluator, cases, FitnessSpec::sae()), n };
            let before = evo.population.clone();
            evo.step(&o);
            rescore_unchanged(evo, &before, &o);
        }
        self.best()
    }

    pub fn best(&self) -> Best {
        [self.hand.best().1, self.obj.best().1]
    }

    pub fn model(&self) -> Level1Model {
        Level1Model { hand: self.hand.best().0.clone(), obj: self.obj.best().0.clone() }
    }
}

/// A hand-written level-1 model, for the levels above's tests and upper bounds: distance ≈
/// 2r / (W · pixel angle), 1050 / W_hand and 570 / W_obj cm with the default camera.
pub fn handwritten_model() -> Level1Model {
    use evojit_engine::tree::Node;
    use evojit_engine::tree::primitives::HeadPrimitive;
    let set = primitive_set();
    let c = |v: f32| {
        Node::Const(set.constants.iter().position(|&x| x == v).expect("a constant") as u16)
    };
    let f = |name: &str| match set.resolve(name).expect("a primitive") {
        HeadPrimitive::Function(k) => Node::Func(k),
        HeadPrimitive::Terminal(k) => Node::Term(k),
    };
    // (div (add 1000 (mul 5 10)) W_hand)
    let hand =
        Tree::new(vec![f("div"), f("add"), c(1000.0), f("mul"), c(5.0), c(10.0), f("W_hand")]);
    // (div (add (mul 100 5) (mul 10 (add 5 2))) W_obj)
    let obj = Tree::new(vec![
        f("div"),
        f("add"),
        f("mul"),
        c(100.0),
        c(5.0),
        f("mul"),
        c(10.0),
        f("add"),
        c(5.0),
        c(2.0),
        f("W_obj"),
    ]);
    Level1Model { hand, obj }
}

#[cfg(test)]
mod tests {
    use super::*;
    use evojit_engine::tree::TreeInterpreter;

    #[test]
    fn recalled_assessments_equal_fresh_ones() {
        use evojit_engine::tree::create::{Method, generate};
        use rand::RngExt;
        let set = primitive_set();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
        let (mut hits, mut calls) = (0, 0);
        for k in 0..300 {
            let mut tree =
                || Tree::new(generate(&set, Method::Grow, 1 + k % 6, 40, true, &mut rng).unwrap());
            let model = Level1Model { hand: tree(), obj: tree() };
            let a = Assessor::new(&model).unwrap();
            let mut recall = Recall::default();
            let mut p = Percept { b_hand: true, b_obj: true, ..Percept::default() };
            for _ in 0..40 {
                // One input changes at a time, to a few values (pixel counts repeat).
                let v = f32::from(rng.random_range(0u8..4)) * 7.5;
                match rng.random_range(0..6) {
                    0 => p.w_hand = v,
                    1 => p.d_hand = v - 10.0,
                    2 => p.w_obj = v,
                    3 => p.d_obj = v - 10.0,
                    4 => p.b_hand = !p.b_hand,
                    _ => p.b_obj = !p.b_obj,
                }
                let before = recall;
                let got = a.assess_recalling(&p, &mut recall);
                let want = a.assess(&p);
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "{model:?} at {p:?}");
                calls += 1;
                hits += usize::from(before.last == recall.last);
            }
        }
        assert!(hits > 1000 && hits < calls, "{hits} of {calls} recalled");
    }

    #[test]
    fn regression_learns_distances_from_apparent_widths() {
        let interp = TreeInterpreter::default();
        let (mut l, first) = Level1::new(200, 10, 3, &interp).unwrap();
        let mut best = first;
        for _ in 0..12 {
            best = l.step(10, &interp);
        }
        // Fresh maps: the chosen trees generalise, within a few times the error of the
        // hand-written 2r/(W·angle) model (partly occluded or clipped objects look smaller).
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
        let (ch, co) = training_cases(&mut rng, 200);
        let error = |a: &Assessor| {
            let mut err = [0.0f64; 2];
            for i in 0..ch.len() {
                let p = Percept {
                    w_hand: ch.inputs[0][i],
                    d_hand: ch.inputs[1][i],
                    w_obj: ch.inputs[2][i],
                    d_obj: ch.inputs[3][i],
                    b_hand: true,
                    b_obj: true,
                    ..Percept::default()
                };
                let s = a.assess(&p);
                err[0] += (s.dis_hand - ch.target[i]).abs() as f64 / 200.0;
                err[1] += (s.dis_obj - co.target[i]).abs() as f64 / 200.0;
            }
            err
        };
        let evolved = error(&Assessor::new(&l.model()).unwrap());
        let exact = error(&Assessor::new(&handwritten_model()).unwrap());
        assert!(exact[0] < 5.0 && exact[1] < 5.0, "hand-written model: {exact:?}");
        assert!(
            evolved[0] < 30.0 && evolved[1] < 30.0,
            "fresh-map errors {evolved:?} (hand-written {exact:?}), last best {best:?}"
        );
        assert!(best[0] < first[0] || best[1] < first[1], "{first:?} -> {best:?}");
    }
}
