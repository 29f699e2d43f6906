//! What several engine test files set up alike.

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
