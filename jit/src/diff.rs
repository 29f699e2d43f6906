//! Differential checking against the reference interpreter, shared by the proptest suite, the
//! regression tests and the cargo-fuzz targets.
//!
//! A program is run by the scalar interpreter, the batched interpreter and the JIT (predict
//! entry and all three fused reductions); every prediction and every lane sum must agree bit
//! for bit (`to_bits`, so signed zeros and infinities count), with one documented exception:
//!
//! **Canonical NaN equality.** Two values are equal if their bits are equal *or both are NaN*.
//! Rust does not define which NaN payload/sign an arithmetic operation returns (RFC 3514:
//! NaN bits are non-deterministic), and LLVM does commute `a + b` / `a * b` in the
//! interpreter, which on x86 changes which operand's NaN propagates when both are NaN. The
//! fuzzer found exactly this in the fused f64 reduction. Every other bit must match; NaN
//! scores are sanitised to `+inf` by `fitness::finish` anyway, so scores are identical.

use evojit_engine::cases::Cases;
use evojit_engine::fitness::{FitnessSpec, LaneSums, Metric};
use evojit_engine::interp::Prepared;
use evojit_engine::isa::Instr;
use evojit_engine::machine::MachineSpec;
use evojit_engine::program::Program;

use crate::linear::{Entry, JitEvaluator, JitValue};

/// The three reductions (one per `Terms` kind).
pub const SPECS: [FitnessSpec; 3] = [
    FitnessSpec { metric: Metric::Sae, linear_scaling: false },
    FitnessSpec { metric: Metric::Mse, linear_scaling: false },
    FitnessSpec { metric: Metric::Mse, linear_scaling: true },
];

/// Canonical NaN equality of machine values (see the module docs).
pub fn same<T: JitValue>(a: T, b: T) -> bool {
    a.bits() == b.bits() || (a.is_nan() && b.is_nan())
}

/// Canonical NaN equality of reduction sums.
pub fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn same_cols<T: JitValue>(a: &[Vec<T>], b: &[Vec<T>]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(*p, *q)))
}

fn same_sums(a: &LaneSums, b: &LaneSums) -> bool {
    a.terms == b.terms
        && a.lanes()
            .iter()
            .zip(b.lanes())
            .all(|(x, y)| x.iter().zip(y).all(|(p, q)| same_f64(*p, *q)))
}

/// Checks one (valid) program on `cases` (which need a target column). `Err` describes the
/// first disagreement.
pub fn check<T: JitValue>(
    jit: &JitEvaluator,
    machine: &MachineSpec,
    program: &Program,
    cases: &Cases<T>,
) -> Result<(), String> {
    check_batch(jit, machine, std::slice::from_ref(program), cases)
}

/// Checks (valid) programs on `cases` (which need a target column), compiled together: one
/// batch per entry (predict and the three fused reductions), as evaluators compile a
/// generation. A fuzz input that carries many programs pays for loading code once per batch
/// rather than once per program. `Err` names the first program that disagrees.
pub fn check_batch<T: JitValue>(
    jit: &JitEvaluator,
    machine: &MachineSpec,
    programs: &[Program],
    cases: &Cases<T>,
) -> Result<(), String> {
    let codes = programs
        .iter()
        .map(|p| p.effective(machine))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("invalid program: {e}"))?;
    let refs: Vec<&[Instr]> = codes.iter().map(Vec::as_slice).collect();
    let at = |k: usize, e: String| {
        if programs.len() == 1 { e } else { format!("program {k} of {}: {e}", programs.len()) }
    };
    let prepared: Vec<Prepared<T>> = codes.iter().map(|c| Prepared::<T>::new(c, machine)).collect();
    let n_out = machine.outputs.len();
    let predicted = jit.compile::<T>(machine, &refs, Entry::Predict).ok_or("compilation failed")?;
    for (k, (prepared, compiled)) in prepared.iter().zip(&predicted).enumerate() {
        let mut scalar = vec![vec![T::default(); cases.len()]; n_out];
        let mut batched = scalar.clone();
        prepared.predict_scalar(cases, &mut scalar);
        prepared.predict_batched(cases, &mut batched);
        if !same_cols(&scalar, &batched) {
            return Err(at(
                k,
                format!("interpreters disagree: scalar {scalar:?} batched {batched:?}"),
            ));
        }
        let jit_out = compiled.predict(cases);
        if !same_cols(&scalar, &jit_out) {
            let (o, c) = first_diff(&scalar, &jit_out);
            return Err(at(
                k,
                format!(
                    "predict differs at output {o} case {c}: interp {:?} ({:#x}) jit {:?} ({:#x}) inputs {:?}",
                    scalar[o][c],
                    scalar[o][c].bits(),
                    jit_out[o][c],
                    jit_out[o][c].bits(),
                    cases.row(c)
                ),
            ));
        }
    }
    drop(predicted);
    for spec in SPECS {
        let fused = jit
            .compile::<T>(machine, &refs, Entry::Fused(spec.terms()))
            .ok_or("compilation failed")?;
        for (k, (prepared, compiled)) in prepared.iter().zip(&fused).enumerate() {
            let s = prepared.sums_scalar(cases, &spec);
            let b = prepared.sums_batched(cases, &spec);
            if !same_sums(&s, &b) {
                return Err(at(k, format!("interpreter sums disagree ({spec:?}): {s:?} vs {b:?}")));
            }
            let j = compiled.sums(cases);
            if !same_sums(&s, &j) {
                return Err(at(
                    k,
                    format!("fused sums differ ({spec:?}): interp {:?} jit {:?}", s.sums, j.sums),
                ));
            }
        }
    }
    Ok(())
}

fn first_diff<T: JitValue>(a: &[Vec<T>], b: &[Vec<T>]) -> (usize, usize) {
    for (o, (x, y)) in a.iter().zip(b).enumerate() {
        for (c, (p, q)) in x.iter().zip(y).enumerate() {
            if !same(*p, *q) {
                return (o, c);
            }
        }
    }
    (0, 0)
}

/// Splits raw genome bytes into `count` programs of (nearly) equal length, each word repaired
/// for `machine` ([`program_from_bytes`]); fewer if there are fewer words than `count`.
pub fn programs_from_bytes(bytes: &[u8], machine: &MachineSpec, count: usize) -> Vec<Program> {
    let words = bytes.len() / 4;
    let count = count.clamp(1, words.max(1));
    (0..count)
        .map(|k| {
            program_from_bytes(
                &bytes[4 * (k * words / count)..4 * ((k + 1) * words / count)],
                machine,
            )
        })
        .collect()
}

/// Builds a program from raw genome bytes: 4 bytes per word, each repaired for `machine`.
pub fn program_from_bytes(bytes: &[u8], machine: &MachineSpec) -> Program {
    let code = bytes
        .chunks_exact(4)
        .map(|w| evojit_engine::isa::repair(u32::from_le_bytes([w[0], w[1], w[2], w[3]]), machine))
        .collect();
    Program::new(code)
}
