//! Neural-network robot controllers (Van Lierde §2.4, §3.3.7, Table 2): the [`Controller`]
//! trait, the five evolvable network types of `robot_controller_type`, the direct
//! genome-to-network mapping, and the reference implementation of one step on nalgebra.
//!
//! The reference ([`Network`]) is the semantics: `evojit-jit`'s compiled step functions must
//! agree with it bit for bit, so every operation and its order is fixed and written down
//! here and in [`topology`] (which connections exist), [`genome`] (what each gene means)
//! and [`sigmoid`] (the one activation function both use).
//!
//! ## One step
//!
//! Inputs are first made safe ([`sigmoid::sanitize_input`]: NaN → 0, clamped to ±10⁶), so
//! every later value is finite. Neurons other than inputs (hidden, then outputs) have a
//! state `y`, a bias `θ`, and for the CTRNN types a gain `g` and a time constant `τ`.
//!
//! * CTRNN types, one explicit Euler step of Beer's equation
//!   `τᵢ dyᵢ/dt = −yᵢ + Σⱼ wⱼᵢ σ(gⱼ(yⱼ + θⱼ)) + Σₖ wₖᵢ xₖ` with step `dt`, all neurons at
//!   once: first every firing rate `zⱼ = σ((yⱼ + θⱼ) · gⱼ)` from the current states, then
//!   for each neuron `netᵢ` (the weighted sum over its sources, see below) and
//!   `yᵢ ← yᵢ + rᵢ · (netᵢ − yᵢ)` with `rᵢ = dt/τᵢ`; the outputs are
//!   `σ((yₒ + θₒ) · gₒ)` of the new output states.
//! * `Perceptron`: no dynamics; layer by layer, `y = net` and `z = σ(y + θ)`, the hidden
//!   layer first, so the outputs see this step's hidden rates.
//!
//! `netᵢ` is a left fold, `s = w₀v₀`, then `s = wⱼvⱼ + s` for each further source value, over
//! the neuron's source blocks in [`topology`] order and, within a block, in source-neuron
//! order. That is exactly the order of nalgebra's `gemv` (column by column), which the
//! reference uses, one `gemv` per block (β = 0 for the first, 1 after).

mod controller;
pub mod genome;
mod reference;
mod remote;
pub mod sigmoid;
pub mod topology;

pub use controller::Controller;
pub use genome::{NetParams, NetParamsError};
pub use reference::{NetState, Network, NetworkController};
pub use remote::{RemoteCommand, RemoteController};
pub use topology::{Block, ControllerType, Layer, NetSpec, NetSpecError, Source};
