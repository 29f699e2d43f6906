//! Programs: the genome (a variable-length string of instruction words) and its decoded form.

use serde::{Deserialize, Serialize};

use crate::effective;
use crate::isa::{self, DecodeError, Instr};
use crate::machine::MachineSpec;

/// Default and hard limits on program length (the paper's Table 1: 256, or 1024).
pub const DEFAULT_MAX_LEN: usize = 256;
pub const HARD_MAX_LEN: usize = 1024;

/// A genome: raw instruction words, each valid for the machine it was made for.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub struct Program {
    pub code: Vec<u32>,
}

/// A word that is not a valid instruction, named by its index in the program.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("word {index} ({word:#010x}): {reason}")]
pub struct LoadError {
    pub index: usize,
    pub word: u32,
    pub reason: DecodeError,
}

impl Program {
    pub fn new(code: Vec<u32>) -> Program {
        Program { code }
    }

    pub fn len(&self) -> usize {
        self.code.len()
    }

    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }

    /// Checks every word and returns the program, or the first invalid word.
    pub fn load(code: Vec<u32>, machine: &MachineSpec) -> Result<Program, LoadError> {
        let program = Program { code };
        program.decode(machine)?;
        Ok(program)
    }

    /// Decodes every word.
    pub fn decode(&self, machine: &MachineSpec) -> Result<Vec<Instr>, LoadError> {
        self.code
            .iter()
            .enumerate()
            .map(|(index, &word)| {
                isa::decode(word, machine).map_err(|reason| LoadError { index, word, reason })
            })
            .collect()
    }

    /// Decodes only the instructions that can influence an output (introns removed).
    ///
    /// Programs built by the variation operators are valid by construction; a program that
    /// is not gives its first invalid word as the error.
    pub fn effective(&self, machine: &MachineSpec) -> Result<Vec<Instr>, LoadError> {
        let all = self.decode(machine)?;
        let mask = effective::mark(&all, machine);
        Ok(all.into_iter().zip(mask).filter_map(|(instr, live)| live.then_some(instr)).collect())
    }
}
