//! The reference step of a network on nalgebra: the semantics the JIT reproduces.

use nalgebra::{DMatrix, DVector, DVectorViewMut};

use super::controller::Controller;
use super::genome::NetParams;
use super::sigmoid::{sanitize_input, sigmoid};
use super::topology::{Layer, NetSpec, Source};

/// A decoded network, its weight blocks as nalgebra matrices.
#[derive(Clone, Debug)]
pub struct Network {
    params: NetParams,
    hidden: Vec<(Source, DMatrix<f32>)>,
    output: Vec<(Source, DMatrix<f32>)>,
}

/// One trial's state of a network: `y` per neuron (hidden, then outputs), plus scratch.
#[derive(Clone, Debug, PartialEq)]
pub struct NetState {
    pub y: DVector<f32>,
    z: DVector<f32>,
    net: DVector<f32>,
    x: DVector<f32>,
}

impl Network {
    pub fn new(params: NetParams) -> Network {
        let spec = params.spec;
        let (mut hidden, mut output) = (Vec::new(), Vec::new());
        for (b, w) in spec.blocks().iter().zip(&params.weights) {
            let m =
                DMatrix::from_row_slice(spec.layer_size(b.target), spec.source_size(b.source), w);
            match b.target {
                Layer::Hidden => hidden.push((b.source, m)),
                Layer::Output => output.push((b.source, m)),
            }
        }
        Network { params, hidden, output }
    }

    pub fn params(&self) -> &NetParams {
        &self.params
    }

    pub fn spec(&self) -> &NetSpec {
        &self.params.spec
    }

    /// The state at the start of a trial: every `y` is 0.
    pub fn state(&self) -> NetState {
        let s = self.spec();
        let n = s.num_neurons();
        NetState {
            y: DVector::zeros(n),
            z: DVector::zeros(n),
            net: DVector::zeros(n),
            x: DVector::zeros(s.num_inputs),
        }
    }

    /// One step (see [`crate::neural`] for the exact operations and their order).
    pub fn step(&self, st: &mut NetState, inputs: &[f32], outputs: &mut [f32]) {
        let spec = *self.spec();
        let p = &self.params;
        assert_eq!(inputs.len(), spec.num_inputs, "inputs");
        assert_eq!(outputs.len(), spec.num_outputs, "outputs");
        for (x, &i) in st.x.iter_mut().zip(inputs) {
            *x = sanitize_input(i);
        }
        let nh = spec.num_net_hidden;
        let n = spec.num_neurons();
        if spec.robot_controller_type.is_ctrnn() {
            for k in 0..n {
                st.z[k] = sigmoid((st.y[k] + p.bias[k]) * p.gain[k]);
            }
            let NetState { net, z, x, .. } = st;
            fold(net.rows_mut(0, nh), &self.hidden, x, z, nh);
            fold(net.rows_mut(nh, n - nh), &self.output, x, z, nh);
            for k in 0..n {
                st.y[k] = st.y[k] + p.rate[k] * (st.net[k] - st.y[k]);
            }
            for (o, out) in outputs.iter_mut().enumerate() {
                let k = nh + o;
                *out = sigmoid((st.y[k] + p.bias[k]) * p.gain[k]);
            }
        } else {
            let NetState { net, z, x, .. } = st;
            fold(net.rows_mut(0, nh), &self.hidden, x, z, nh);
            for k in 0..nh {
                st.y[k] = st.net[k];
                st.z[k] = sigmoid(st.y[k] + p.bias[k]);
            }
            let NetState { net, z, x, .. } = st;
            fold(net.rows_mut(nh, n - nh), &self.output, x, z, nh);
            for (o, out) in outputs.iter_mut().enumerate() {
                let k = nh + o;
                st.y[k] = st.net[k];
                *out = sigmoid(st.y[k] + p.bias[k]);
            }
        }
    }
}

/// `net = Σ blocks`, one `gemv` per block: the first overwrites (β = 0), the others add.
fn fold(
    mut net: DVectorViewMut<'_, f32>,
    blocks: &[(Source, DMatrix<f32>)],
    x: &DVector<f32>,
    z: &DVector<f32>,
    nh: usize,
) {
    let no = z.len() - nh;
    for (i, (source, m)) in blocks.iter().enumerate() {
        let beta = if i == 0 { 0.0 } else { 1.0 };
        match source {
            Source::Input => net.gemv(1.0, m, x, beta),
            Source::Hidden => net.gemv(1.0, m, &z.rows(0, nh), beta),
            Source::Output => net.gemv(1.0, m, &z.rows(nh, no), beta),
        }
    }
}

/// A [`Network`] with its own state, as a [`Controller`].
#[derive(Clone, Debug)]
pub struct NetworkController {
    net: Network,
    state: NetState,
}

impl NetworkController {
    pub fn new(net: Network) -> NetworkController {
        let state = net.state();
        NetworkController { net, state }
    }

    pub fn state(&self) -> &NetState {
        &self.state
    }
}

impl Controller for NetworkController {
    fn num_inputs(&self) -> usize {
        self.net.spec().num_inputs
    }
    fn num_outputs(&self) -> usize {
        self.net.spec().num_outputs
    }
    fn reset(&mut self) {
        self.state = self.net.state();
    }
    fn step(&mut self, sensors: &[f32], motors: &mut [f32]) {
        self.net.step(&mut self.state, sensors, motors);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neural::genome::NetParams;
    use crate::neural::topology::ControllerType;

    /// A hand-computed CTRNN step: one input, one output neuron, no hidden layer.
    #[test]
    fn one_neuron_follows_beers_equation() {
        let spec = NetSpec::new(ControllerType::CtrnnML, 1, 0, 1);
        let params = NetParams {
            spec,
            weights: vec![vec![2.0]],
            bias: vec![0.5],
            gain: vec![1.0],
            rate: vec![0.25],
        };
        let net = Network::new(params);
        let mut st = net.state();
        let mut out = [0.0];
        net.step(&mut st, &[1.0], &mut out);
        // z = σ(0 + 0.5) unused (no recurrence); net = 2·1; y = 0 + 0.25·(2 − 0) = 0.5.
        assert_eq!(st.y[0], 0.5);
        assert_eq!(out[0], sigmoid(1.0));
        net.step(&mut st, &[1.0], &mut out);
        assert_eq!(st.y[0], 0.5 + 0.25 * (2.0 - 0.5));
    }

    /// The fold order is nalgebra's: `w₀v₀`, then `wⱼvⱼ + s` left to right.
    #[test]
    fn sums_fold_left_in_source_order() {
        let spec = NetSpec::new(ControllerType::Perceptron, 3, 0, 1);
        let w = vec![1.0, 1.0, 1.0];
        let net = Network::new(NetParams {
            spec,
            weights: vec![w],
            bias: vec![0.0],
            gain: vec![1.0],
            rate: vec![1.0],
        });
        let mut st = net.state();
        let mut out = [0.0];
        // (1e8 + −1e8) + 1 = 1, whereas 1e8 + (−1e8 + 1) = 0 in f32... with inputs
        // clamped to 1e6: (1e6 − 1e6) + 0.01 = 0.01 but 1e6 + (−1e6 + 0.01) ≠ 0.01.
        net.step(&mut st, &[1.0e6, -1.0e6, 0.01], &mut out);
        assert_eq!(st.y[0], 0.01);
    }
}
