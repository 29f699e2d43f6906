//! The remote controller (§3.3.7.2): a person drives a robot from the keyboard while
//! viewing. The viewer's key handling sends [`RemoteCommand`]s down a channel; the
//! controller applies the latest ones at each step and holds the motor values in between.

use std::sync::mpsc::Receiver;

use super::controller::Controller;

/// What the keyboard side asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum RemoteCommand {
    /// Sets every motor value (values are clamped to [0, 1]; missing motors keep theirs).
    Set(Vec<f32>),
    /// Adds `delta` to one motor's value (a key held down), clamped to [0, 1].
    Nudge { motor: usize, delta: f32 },
    /// Every motor back to `rest` (the wheels' standstill value).
    Stop,
}

/// Motor values driven by commands from a channel; sensors are ignored.
#[derive(Debug)]
pub struct RemoteController {
    commands: Receiver<RemoteCommand>,
    motors: Vec<f32>,
    rest: f32,
    num_inputs: usize,
}

impl RemoteController {
    /// `rest` is the motor value meaning "stand still" (0.5 for wheels whose [0, 1] speed
    /// maps to ±maximum); motors start there.
    pub fn new(
        commands: Receiver<RemoteCommand>,
        num_inputs: usize,
        num_outputs: usize,
        rest: f32,
    ) -> RemoteController {
        RemoteController { commands, motors: vec![rest; num_outputs], rest, num_inputs }
    }

    fn apply(&mut self, c: RemoteCommand) {
        match c {
            RemoteCommand::Set(v) => {
                for (m, x) in self.motors.iter_mut().zip(v) {
                    *m = clamp01(x);
                }
            }
            RemoteCommand::Nudge { motor, delta } => {
                if let Some(m) = self.motors.get_mut(motor) {
                    *m = clamp01(*m + delta);
                }
            }
            RemoteCommand::Stop => self.motors.fill(self.rest),
        }
    }
}

fn clamp01(x: f32) -> f32 {
    if x.is_nan() { 0.5 } else { x.clamp(0.0, 1.0) }
}

impl Controller for RemoteController {
    fn num_inputs(&self) -> usize {
        self.num_inputs
    }
    fn num_outputs(&self) -> usize {
        self.motors.len()
    }
    fn reset(&mut self) {
        self.motors.fill(self.rest);
    }
    fn step(&mut self, _sensors: &[f32], motors: &mut [f32]) {
        // A closed channel (viewer gone) leaves the last values in force.
        while let Ok(c) = self.commands.try_recv() {
            self.apply(c);
        }
        motors.copy_from_slice(&self.motors);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn applies_queued_commands_and_holds_values() {
        let (tx, rx) = std::sync::mpsc::channel();
        let mut c = RemoteController::new(rx, 3, 2, 0.5);
        let mut m = [0.0; 2];
        c.step(&[0.0; 3], &mut m);
        assert_eq!(m, [0.5, 0.5]);
        tx.send(RemoteCommand::Set(vec![1.0, 2.0])).unwrap();
        tx.send(RemoteCommand::Nudge { motor: 0, delta: -0.25 }).unwrap();
        c.step(&[0.0; 3], &mut m);
        assert_eq!(m, [0.75, 1.0]);
        c.step(&[0.0; 3], &mut m);
        assert_eq!(m, [0.75, 1.0], "held between commands");
        tx.send(RemoteCommand::Stop).unwrap();
        drop(tx);
        c.step(&[0.0; 3], &mut m);
        assert_eq!(m, [0.5, 0.5]);
    }
}
