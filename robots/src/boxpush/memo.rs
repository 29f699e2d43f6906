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
//! stage's time once the moves themselves were shared: docs/gprl.md). An entry holds the
//! next action number and its terminal together, so a step needs no second table. The
//! steps taken are those of the program's own `step`, so trials are unchanged.
//!
//! A flattened program does better still: [`FlatTable`] holds every transition at once
//! (`FlatControl::fill_table`, linear in the tree times the 72 situations, cheaper than the
//! memo's misses were), so no step walks the program at all.

use evojit_engine::tree::flat::FlatControl;

/// Situations of the ideal world.
pub const SITUATIONS: usize = 72;

/// The situation number of the ideal world's three sensor outcomes
/// (`if_box_ahead` in 0..2, `box_where` and `goal_where` in 0..6).
#[inline]
pub fn situation(s: [u8; 3]) -> usize {
    debug_assert!(s[0] < 2 && s[1] < 6 && s[2] < 6, "ideal-world outcomes {s:?}");
    usize::from(s[0]) * 36 + usize::from(s[1]) * 6 + usize::from(s[2])
}

/// Sensor `s`'s outcome in situation `j` (`[s][j]`), the inverse of [`situation`].
pub const OUTCOMES: [[u8; SITUATIONS]; 3] = {
    let mut o = [[0u8; SITUATIONS]; 3];
    let mut j = 0;
    while j < SITUATIONS {
        o[0][j] = (j / 36) as u8;
        o[1][j] = (j / 6 % 6) as u8;
        o[2][j] = (j % 6) as u8;
        j += 1;
    }
    o
};

/// A program's transitions as [`crate::boxpush::trie::run_block`] takes them.
pub trait Transitions {
    /// (next state, terminal of the action taken) after `state` in a world state whose
    /// sensors show `sensors`, situation number `sit`.
    fn next(&mut self, state: u32, sensors: [u8; 3], sit: usize) -> (u32, usize);
}

/// Every transition of one flattened program (see the module doc). A state is the node a
/// step starts at (`FlatControl::entry`), as `node << 1 | is_branch`; entry
/// `node × 72 + situation` of a branch node's row (entry `node × 72` of an action node's,
/// which does the same in every situation) is `next state << 2 | terminal`: a step is
/// one load.
#[derive(Default)]
pub struct FlatTable {
    table: Vec<u32>,
}

impl FlatTable {
    /// Holds `f`'s transitions; returns its start state. None (nothing loaded) for a
    /// program whose node numbers or terminals do not fit an entry.
    pub fn load(&mut self, f: &FlatControl) -> Option<u32> {
        let state = |k: u32| f.entry(k) << 1 | u32::from(f.is_branch(f.entry(k)));
        let fits = (0..=f.actions() as u32).all(|k| f.entry(k) < 1 << 29)
            && (1..=f.actions() as u32).all(|k| f.action(k).0 < 4);
        if !fits {
            return None;
        }
        let views: Vec<&[u8]> = OUTCOMES.iter().map(|o| o.as_slice()).collect();
        let pack = |k: u32| state(k) << 2 | f.action(k).0 as u32;
        f.fill_table(SITUATIONS, &views, pack, &mut self.table);
        Some(state(0))
    }
}

impl Transitions for &FlatTable {
    #[inline]
    fn next(&mut self, state: u32, _sensors: [u8; 3], sit: usize) -> (u32, usize) {
        // An action node's row has one entry: the mask keeps the situation for branches.
        let mask = 0usize.wrapping_sub((state & 1) as usize);
        let e = self.table[(state >> 1) as usize * SITUATIONS + (sit & mask)];
        (e >> 2, (e & 3) as usize)
    }
}

/// A [`StepMemo`] of a program given by its step function and terminals, as
/// [`Transitions`] (the start state is 0).
pub struct Memoised<'a, S, T> {
    pub memo: &'a mut StepMemo,
    pub step: S,
    pub terminal: T,
}

impl<S: FnMut(u32, [u8; 3]) -> u32, T: Fn(u32) -> usize> Transitions for Memoised<'_, S, T> {
    #[inline]
    fn next(&mut self, state: u32, sensors: [u8; 3], sit: usize) -> (u32, usize) {
        let step = &mut self.step;
        self.memo.next(state, sit, || step(state, sensors), &self.terminal)
    }
}

/// Action numbers a [`StepMemo`] can hold (an entry is `number << 2 | terminal`).
pub const MAX_ACTIONS: usize = (u32::MAX >> 2) as usize;

/// The transition table of one program at a time (see the module doc): entry
/// `state × 72 + situation` is `next << 2 | terminal of next`, 0 while unknown (action
/// numbers start at 1).
#[derive(Default)]
pub struct StepMemo {
    next: Vec<u32>,
    touched: Vec<u32>,
}

impl StepMemo {
    /// Forgets the last program's transitions (only the entries it set are cleared) and
    /// makes room for one of `actions` actions; false (nothing to memoise into) when
    /// `actions` exceeds [`MAX_ACTIONS`].
    pub fn start(&mut self, actions: usize) -> bool {
        for &i in &self.touched {
            self.next[i as usize] = 0;
        }
        self.touched.clear();
        if actions > MAX_ACTIONS {
            return false;
        }
        let size = (actions + 1) * SITUATIONS;
        if self.next.len() < size {
            self.next.resize(size, 0);
        }
        true
    }

    /// (next action number, its terminal) after `state` in `situation`, computed by
    /// `step` (next number) and `terminal` the first time.
    #[inline]
    pub fn next(
        &mut self,
        state: u32,
        sit: usize,
        step: impl FnOnce() -> u32,
        terminal: impl FnOnce(u32) -> usize,
    ) -> (u32, usize) {
        let i = state as usize * SITUATIONS + sit;
        let mut e = self.next[i];
        if e == 0 {
            let n = step();
            let t = terminal(n);
            assert!(n >= 1 && t < 4, "action number {n}, terminal {t}: not an ideal-world program");
            e = n << 2 | t as u32;
            self.next[i] = e;
            self.touched.push(i as u32);
        }
        (e >> 2, (e & 3) as usize)
    }
}
