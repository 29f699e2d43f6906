//! Invariants of random initialisation and the variation operators, as property tests:
//! closure (every word decodes), length bounds, conservation of material, one-word mutation.

mod common;

use evojit_engine::init;
use evojit_engine::isa::{self, Op};
use evojit_engine::machine::ConstantTable;
use evojit_engine::variation::{
    BitFlipMutation, ImmediateMutation, LinearVariation, TwoPointCrossover, Variation,
};
use evojit_engine::{MachineSpec, Program};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn float_machine() -> MachineSpec {
    let mut m = MachineSpec::float(
        vec!["x".into(), "y".into()],
        vec!["out".into()],
        ConstantTable::draw(50, 5.0, 3),
    );
    m.ops.extend([Op::Sin, Op::Cos, Op::Exp, Op::Log, Op::Sqrt, Op::Abs]);
    m
}

fn machines() -> [MachineSpec; 2] {
    [common::khepera_machine(), float_machine()]
}

fn all_decode(p: &Program, m: &MachineSpec) -> bool {
    p.code.iter().all(|&w| isa::decode(w, m).is_ok())
}

fn sorted(mut v: Vec<u32>) -> Vec<u32> {
    v.sort_unstable();
    v
}

#[test]
fn machines_are_valid() {
    for m in machines() {
        m.validate().unwrap();
    }
}

#[test]
fn random_words_cover_fields_and_decode() {
    for m in machines() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut ops = std::collections::HashSet::new();
        let mut dsts = std::collections::HashSet::new();
        let mut imm = 0;
        for _ in 0..20_000 {
            let w = init::random_word(&m, &mut rng);
            let i = isa::decode(w, &m).expect("random word must decode");
            ops.insert(i.op);
            dsts.insert(i.dst);
            if matches!(i.src2, isa::Operand::Imm(_)) {
                imm += 1;
            }
        }
        assert_eq!(ops.len(), m.ops.len());
        assert_eq!(dsts.len(), m.writable());
        assert!(imm > 3000, "immediates with p 0.5 for binary ops, got {imm}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_programs_respect_length_range(seed: u64, lo in 1usize..20, extra in 0usize..20) {
        for m in machines() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let p = init::random_program(&m, lo, lo + extra, &mut rng);
            prop_assert!((lo..=lo + extra).contains(&p.len()));
            prop_assert!(all_decode(&p, &m));
        }
    }

    #[test]
    fn crossover_closure_bounds_and_conservation(seed: u64, la in 1usize..40, lb in 1usize..40, max_len in 1usize..60) {
        for m in machines() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = init::random_program(&m, la, la, &mut rng);
            let b = init::random_program(&m, lb, lb, &mut rng);
            let x = TwoPointCrossover { max_len };
            let (c, d) = x.vary(&a, &b, &m, &mut rng);
            prop_assert!(all_decode(&c, &m) && all_decode(&d, &m));
            let parents = sorted([a.code.clone(), b.code.clone()].concat());
            prop_assert_eq!(sorted([c.code.clone(), d.code.clone()].concat()), parents);
            let copies = c == a && d == b;
            if !copies {
                prop_assert!((1..=max_len).contains(&c.len()) && (1..=max_len).contains(&d.len()));
            }
        }
    }

    #[test]
    fn bit_flip_changes_exactly_one_word(seed: u64, len in 1usize..40) {
        for m in machines() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = init::random_program(&m, len, len, &mut rng);
            let mut b = a.clone();
            let k = BitFlipMutation.mutate(&mut b, &m, &mut rng);
            prop_assert!(all_decode(&b, &m));
            prop_assert_eq!(a.len(), b.len());
            let changed: Vec<usize> = (0..len).filter(|&i| a.code[i] != b.code[i]).collect();
            prop_assert_eq!(changed.len(), 1);
            prop_assert_eq!(Some(changed[0]), k);
            // Only bits 0..=29 are ever touched.
            prop_assert_eq!(a.code[changed[0]] >> 30, b.code[changed[0]] >> 30);
        }
    }

    #[test]
    fn immediate_mutation_keeps_validity(seed: u64, len in 1usize..40) {
        for m in machines() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = init::random_program(&m, len, len, &mut rng);
            let mut b = a.clone();
            let k = ImmediateMutation::default().mutate(&mut b, &m, &mut rng);
            prop_assert!(all_decode(&b, &m));
            let changed: Vec<usize> = (0..len).filter(|&i| a.code[i] != b.code[i]).collect();
            prop_assert!(changed.len() <= 1);
            if let Some(&i) = changed.first() {
                prop_assert_eq!(Some(i), k);
                // Only the immediate field differs.
                prop_assert_eq!(a.code[i] & !0x1FFF, b.code[i] & !0x1FFF);
                if !m.kind.is_float() {
                    let (x, y) = ((a.code[i] & 0x1FFF) as i32, (b.code[i] & 0x1FFF) as i32);
                    prop_assert!((0..=8191).contains(&y) && x != y);
                }
            }
        }
    }

    #[test]
    fn linear_variation_closure_and_bounds(seed: u64, la in 1usize..64, lb in 1usize..64) {
        for m in machines() {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = init::random_program(&m, la, la, &mut rng);
            let b = init::random_program(&m, lb, lb, &mut rng);
            let v = LinearVariation { crossover_rate: 0.9, mutation_rate: 1.0, immediate_rate: 0.3, max_len: 64 };
            let (c, d) = v.vary(&a, &b, &m, &mut rng);
            prop_assert!(all_decode(&c, &m) && all_decode(&d, &m));
            prop_assert!((1..=64).contains(&c.len()) && (1..=64).contains(&d.len()));
        }
    }
}

#[test]
fn crossover_changes_lengths() {
    let m = common::khepera_machine();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let a = init::random_program(&m, 20, 20, &mut rng);
    let b = init::random_program(&m, 20, 20, &mut rng);
    let x = TwoPointCrossover { max_len: 256 };
    let lens: std::collections::HashSet<usize> =
        (0..200).map(|_| x.vary(&a, &b, &m, &mut rng).0.len()).collect();
    assert!(lens.len() > 10, "independent cut points give varied lengths: {lens:?}");
}

#[test]
fn crossover_without_room_returns_parents() {
    let m = common::khepera_machine();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let a = init::random_program(&m, 1, 1, &mut rng);
    let b = init::random_program(&m, 5, 5, &mut rng);
    // b's child keeps at least 4 of b's 5 words: it can never fit a limit of 1.
    let (c, d) = TwoPointCrossover { max_len: 1 }.vary(&a, &b, &m, &mut rng);
    assert_eq!((c, d), (a, b));
}

#[test]
fn bit_flip_repairs_the_smallest_machine() {
    // One calculation register, one output, no inputs: most flips are out of range.
    let m = MachineSpec { inputs: vec![], calc_registers: 1, ..common::khepera_machine() };
    m.validate().unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for _ in 0..2000 {
        let a = init::random_program(&m, 3, 3, &mut rng);
        let mut b = a.clone();
        assert!(BitFlipMutation.mutate(&mut b, &m, &mut rng).is_some());
        assert!(all_decode(&b, &m));
    }
}
