//! The experiment families this build ships, as the registry `evojit run` dispatches on.
//! A new family (tree-GP box pushing, CTRNN s-bots, subsumption) adds one `.with` line.

use crate::khepera::family::{ControlFamily, MemoryFamily};
use crate::lifecycle::Registry;

pub fn registry() -> Registry {
    Registry::new()
        .with::<ControlFamily>()
        .with::<MemoryFamily>()
        .with::<crate::boxpush::gp_family::GpFamily>()
        .with::<crate::boxpush::real_family::AiboFamily>()
        .with::<crate::boxpush::real_family::HoapFamily>()
        .with::<crate::subsumption::family::SubsumptionFamily>()
        .with::<crate::subsumption::family::DirectFamily>()
        .with::<crate::sbot::family::SbotFamily>()
}
