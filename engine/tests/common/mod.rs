//! What several engine test files set up alike.
// Each test file compiles this module on its own and uses only some of it.
#![allow(dead_code)]

use std::sync::Arc;

use evojit_engine::{Cases, FitnessSpec, Interpreter, MachineSpec, Regression, data};

/// Nordin's integer machine and the SAE objective (interpreted) on the training cases of a
/// built-in problem, seed 1.
pub fn regression_i32(problem: &str) -> (MachineSpec, Regression<i32>) {
    let (train, _) = data::find(problem).unwrap().generate(1).unwrap();
    let m = MachineSpec::nordin(train.names.clone(), vec!["y".into()]);
    let cases = Cases::<i32>::from_f64(&train.columns, &train.target).unwrap();
    let r = Regression::new(m.clone(), Arc::new(Interpreter::default()), cases, FitnessSpec::sae())
        .unwrap();
    (m, r)
}

/// Nordin's integer machine as the Khepera experiments use it: the 8 IR sensors `s0..s7` in,
/// `motor1`, `motor2` out.
pub fn khepera_machine() -> MachineSpec {
    MachineSpec::nordin(
        (0..8).map(|k| format!("s{k}")).collect(),
        vec!["motor1".into(), "motor2".into()],
    )
}
