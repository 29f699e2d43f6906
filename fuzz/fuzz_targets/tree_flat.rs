//! Raw bytes → a batch of control programs → the flat table (`engine::tree::flat`, the
//! box-pushing GP stage's `auto` backend) against the control interpreter, action by
//! action at the same nodes, and its whole transition table (`FlatControl::fill_table`)
//! against its own step, state by state, in random sensor situations.
#![no_main]
use evojit_engine::tree::control;
use evojit_engine::tree::flat::FlatControl;
use evojit_engine::tree::{Limits, PrimitiveSet};
use evojit_jit::tree::diff::{HashedStream, mixed_control_set, tree_from_bytes};
use libfuzzer_sys::fuzz_target;

fn take(d: &mut &[u8]) -> u8 {
    let Some((&b, rest)) = d.split_first() else { return 0 };
    *d = rest;
    b
}

fuzz_target!(|data: &[u8]| {
    let d = &mut &data[..];
    let set =
        if take(d).is_multiple_of(2) { PrimitiveSet::box_pushing() } else { mixed_control_set() };
    let steps = usize::from(take(d)) % 160;
    let stop = usize::from(take(d));
    let seed = u64::from(take(d)) | u64::from(take(d)) << 8;
    // Situations: every sensor's outcome in each (0..9, past every arity).
    let m = 1 + usize::from(take(d)) % 16;
    let outcomes: Vec<Vec<u8>> = (0..3).map(|_| (0..m).map(|_| take(d) % 9).collect()).collect();
    let views: Vec<&[u8]> = outcomes.iter().map(|o| o.as_slice()).collect();
    let limits = Limits { max_size: 150, max_depth: 15 };
    let mut table = Vec::new();
    for k in 0..16u64 {
        if d.is_empty() && k > 0 {
            break;
        }
        let t = tree_from_bytes(&set, d, &limits);
        let flat = FlatControl::new(&t, &set).expect("a control tree");
        let mut a = HashedStream::new(seed ^ k, stop);
        let mut b = HashedStream::new(seed ^ k, stop);
        let na = control::run_trial(&t, &set, &mut a, steps).expect("a control tree");
        let nb = flat.run_trial(&mut b, steps);
        assert_eq!((na, &a.log), (nb, &b.log), "flat vs interpreter: {}", t.to_sexpr(&set));
        flat.fill_table(m, &views, |n| n * 3 + 1, &mut table);
        for state in 0..=flat.actions() as u32 {
            let row = flat.entry(state) as usize * m;
            for j in 0..m {
                let got =
                    if flat.is_branch(flat.entry(state)) { table[row + j] } else { table[row] };
                let want = flat.step(state, |s| usize::from(outcomes[s][j]));
                assert_eq!(got, want * 3 + 1, "table vs step: {}", t.to_sexpr(&set));
            }
        }
    }
});
