//! A control program's transitions, memoised per (state, situation).
//!
//! A compiled or flattened control program is a state machine: the next action number is
//! a pure function of the last one and the sensors' outcomes. The ideal world has 72
//! situations (`if_box_ahead` 2 × `box_where` 6 × `goal_where` 6), so a program of `A`
//! actions has at most `(A + 1) × 72` transitions, while a generation runs it for thousands
//! of steps (100 trials of 20-40 moves) that mostly repeat a few of them (pushing straight
//! on, turning until the box is centred). [`StepMemo`] remembers each transition the first
//! time the program makes it, so a repeated step is one table load instead of a walk down
//! the program's branches (a chain of unpredictable jumps, measured as most of the GP
//! stage's time once the moves themselves were shared: docs/gprl.md). The steps taken are
//! those of the program's own `step`, so trials are unchanged.

use evojit_engine::tree::control::World;

/// Situations of the ideal world.
pub const SITUATIONS: usize = 72;

/// The situation number of the ideal world's three sensor outcomes
/// (`if_box_ahead` in 0..2, `box_where` and `goal_where` in 0..6).
#[inline]
pub fn situation(s: [u8; 3]) -> usize {
    debug_assert!(s[0] < 2 && s[1] < 6 && s[2] < 6, "ideal-world outcomes {s:?}");
    usize::from(s[0]) * 36 + usize::from(s[1]) * 6 + usize::from(s[2])
}

/// A [`World`] that reports the three ideal-world sensor outcomes at once.
pub trait Situated: World {
    fn sensors(&self) -> [u8; 3];
}

/// The transition table of one program at a time (see the module doc): entry
/// `state × 72 + situation` is the next action number, 0 while unknown.
#[derive(Default)]
pub struct StepMemo {
    next: Vec<u16>,
    touched: Vec<u32>,
}

impl StepMemo {
    /// Forgets the last program's transitions (only the entries it set are cleared).
    pub fn clear(&mut self) {
        for &i in &self.touched {
            self.next[i as usize] = 0;
        }
        self.touched.clear();
    }

    /// One trial of a program of `actions` actions whose next action number after `state`
    /// (0: the start) is `step(state, sensors)`, and whose action number `k` is
    /// `action(k) = (terminal, node)`: the semantics of `FlatControl::run_trial`. Returns
    /// the actions taken. Programs of 2^16 or more actions are run without the memo.
    #[inline]
    pub fn run_trial<W: Situated>(
        &mut self,
        actions: usize,
        mut step: impl FnMut(u32, [u8; 3]) -> u32,
        action: impl Fn(u32) -> (usize, usize),
        w: &mut W,
        max_steps: usize,
    ) -> usize {
        if max_steps == 0 || w.done() {
            return 0;
        }
        let memo = actions < usize::from(u16::MAX);
        let size = (actions + 1) * SITUATIONS;
        if memo && self.next.len() < size {
            self.next.resize(size, 0);
        }
        let memo = memo && self.next.len() >= size;
        let (mut state, mut steps) = (0u32, 0);
        loop {
            let sensors = w.sensors();
            let i = state as usize * SITUATIONS + situation(sensors);
            state = match self.next.get(i) {
                Some(&known) if known != 0 => u32::from(known),
                // A state beyond `actions` (none is known) is stepped, not memoised.
                Some(_) if memo => {
                    let next = step(state, sensors);
                    if next < u32::from(u16::MAX) {
                        self.next[i] = next as u16;
                        self.touched.push(i as u32);
                    }
                    next
                }
                _ => step(state, sensors),
            };
            let (a, node) = action(state);
            w.act(a, node);
            steps += 1;
            if steps >= max_steps || w.done() {
                return steps;
            }
        }
    }
}
