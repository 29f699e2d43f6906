//! Level 0, image processing (seed 001 §3.3.2, Fig. 9; fixed code): from one scan line, the
//! width `W` (pixels) and the offset `D` of the centre from the image centre (pixels,
//! positive to the right) of the hand and of the object, and whether each is in view (`B`).
//! The object is the cylinder until the hand holds it, then the goal (level 3 says which).
//!
//! The hand's front half (its gripper turret) has a colour of its own: level 0 also reports
//! that part's width and offset (`W_grip`, `D_grip`, within the hand's), from which
//! [`Percept::facing`] tells which way the hand faces relative to the eye.
//!
//! An object that touches the left or right edge of the image is cut off by it, so its width
//! says nothing about its distance: level 0 reports it as not in view (B false, W and D 0),
//! and the eye has to turn to see it whole.

use evojit_sim::eyehand::{Blob, Colour};

/// Level 0's six outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percept {
    pub w_hand: f32,
    pub d_hand: f32,
    pub w_obj: f32,
    pub d_obj: f32,
    pub b_hand: bool,
    pub b_obj: bool,
    /// Pixels of the hand's front half (part of `w_hand`) and their centre's offset.
    pub w_grip: f32,
    pub d_grip: f32,
}

impl Percept {
    /// Widths and offsets of the hand, the object and the gripper; in view when it has pixels.
    fn from_parts(hand: (f32, f32), obj: (f32, f32), grip: (f32, f32)) -> Percept {
        Percept {
            w_hand: hand.0,
            d_hand: hand.1,
            w_obj: obj.0,
            d_obj: obj.1,
            b_hand: hand.0 > 0.0,
            b_obj: obj.0 > 0.0,
            w_grip: grip.0,
            d_grip: grip.1,
        }
    }

    /// Processes a scan line, looking for the hand and for `object`.
    pub fn of(line: &[Colour], object: Colour) -> Percept {
        let hand = [Colour::Hand, Colour::Gripper];
        let (w_hand, d_hand) = blob(line, |c| hand.contains(&c));
        let (w_grip, d_grip) =
            if w_hand > 0.0 { blob(line, |c| c == Colour::Gripper) } else { (0.0, 0.0) };
        let (w_obj, d_obj) = blob(line, |c| c == object);
        Percept::from_parts((w_hand, d_hand), (w_obj, d_obj), (w_grip, d_grip))
    }

    /// The same from the pixel counts of the hand, the cylinder and the goal post
    /// ([`evojit_sim::eyehand::EyeHand::blobs`]) in a line of `pixels`: what the trials use,
    /// since it needs no drawing.
    pub fn of_blobs(blobs: &[Blob; 3], object: Colour, pixels: usize) -> Percept {
        let offset = |n: usize, sum: usize| {
            let centre = sum as f32 / n as f32 + 0.5;
            (n as f32, centre - pixels as f32 / 2.0)
        };
        let pick = |b: &Blob| {
            if b.pixels == 0 || b.first == 0 || b.last + 1 == pixels {
                return (0.0, 0.0);
            }
            offset(b.pixels, b.index_sum)
        };
        let (w_hand, d_hand) = pick(&blobs[0]);
        let (w_grip, d_grip) = if w_hand > 0.0 && blobs[0].front_pixels > 0 {
            offset(blobs[0].front_pixels, blobs[0].front_sum)
        } else {
            (0.0, 0.0)
        };
        let (w_obj, d_obj) = pick(&blobs[if object == Colour::Goal { 2 } else { 1 }]);
        Percept::from_parts((w_hand, d_hand), (w_obj, d_obj), (w_grip, d_grip))
    }

    /// The inputs of level 1, in the order of equation (1): W_hand, D_hand, W_obj, D_obj,
    /// B_hand, B_obj (booleans as 0 or 1).
    pub fn inputs(&self) -> [f32; 6] {
        [
            self.w_hand,
            self.d_hand,
            self.w_obj,
            self.d_obj,
            f32::from(u8::from(self.b_hand)),
            f32::from(u8::from(self.b_obj)),
        ]
    }
}

impl Percept {
    /// Which way the hand faces, relative to the direction from the hand to the eye
    /// (radians, counter-clockwise positive; `None` when the hand is not in view). Seen
    /// from the eye, the front half of a disc turned by ψ from facing the eye covers the
    /// share (1 + cos ψ) / 2 of its width, on the side it turns to: ψ = ±acos(2f − 1),
    /// positive when the front lies right of the body's centre in the image.
    pub fn facing(&self) -> Option<f32> {
        if !self.b_hand {
            return None;
        }
        let f = (self.w_grip / self.w_hand).clamp(0.0, 1.0);
        let psi = (2.0 * f - 1.0).acos();
        Some(if self.w_grip > 0.0 && self.d_grip < self.d_hand { -psi } else { psi })
    }
}

/// Names of [`Percept::inputs`].
pub const INPUTS: [&str; 6] = ["W_hand", "D_hand", "W_obj", "D_obj", "B_hand", "B_obj"];

/// Width and centre offset of the pixels of the colours `of` accepts (0, 0 when none, or
/// when cut off by the image's edge).
fn blob(line: &[Colour], of: impl Fn(Colour) -> bool) -> (f32, f32) {
    let (mut n, mut sum) = (0usize, 0usize);
    for (k, &c) in line.iter().enumerate() {
        if of(c) {
            n += 1;
            sum += k;
        }
    }
    if n == 0 || line.first().is_some_and(|&c| of(c)) || line.last().is_some_and(|&c| of(c)) {
        return (0.0, 0.0);
    }
    let centre = sum as f32 / n as f32 + 0.5;
    (n as f32, centre - line.len() as f32 / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blobs_give_the_percept_of_the_drawn_line() {
        use evojit_sim::eyehand::{EyeHand, Map};
        use rand::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..300 {
            let w = EyeHand::new(Map::random(&mut rng));
            for object in [Colour::Cylinder, Colour::Goal] {
                let a = Percept::of(&w.scan(), object);
                let b = Percept::of_blobs(&w.blobs(), object, w.camera.pixels);
                assert_eq!(a, b);
            }
        }
    }

    #[test]
    fn widths_offsets_and_presence() {
        let mut line = vec![Colour::Wall; 10];
        line[1] = Colour::Hand;
        line[2] = Colour::Hand;
        line[7] = Colour::Cylinder;
        let p = Percept::of(&line, Colour::Cylinder);
        assert_eq!((p.w_hand, p.d_hand), (2.0, -3.0));
        assert_eq!((p.w_obj, p.d_obj), (1.0, 2.5));
        assert!(p.b_hand && p.b_obj);
        let q = Percept::of(&line, Colour::Goal);
        assert!(!q.b_obj && q.w_obj == 0.0);
        assert_eq!(q.inputs(), [2.0, -3.0, 0.0, 0.0, 1.0, 0.0]);
        // Cut off by the image's edge: not in view.
        line[0] = Colour::Hand;
        let r = Percept::of(&line, Colour::Cylinder);
        assert!(!r.b_hand && r.w_hand == 0.0 && r.b_obj);
        assert_eq!(r.facing(), None);
    }

    #[test]
    fn the_gripper_share_and_side_give_the_facing() {
        let mut line = vec![Colour::Wall; 12];
        line[2..6].copy_from_slice(&[Colour::Hand, Colour::Hand, Colour::Gripper, Colour::Gripper]);
        let p = Percept::of(&line, Colour::Cylinder);
        assert_eq!((p.w_hand, p.w_grip), (4.0, 2.0));
        // Half the width, on the right: turned a quarter counter-clockwise from the eye.
        let half_pi = std::f32::consts::FRAC_PI_2;
        assert!((p.facing().unwrap() - half_pi).abs() < 1e-6);
        line[2..6].copy_from_slice(&[Colour::Gripper, Colour::Gripper, Colour::Hand, Colour::Hand]);
        assert!((Percept::of(&line, Colour::Cylinder).facing().unwrap() + half_pi).abs() < 1e-6);
        line[2..6].fill(Colour::Gripper);
        assert_eq!(Percept::of(&line, Colour::Cylinder).facing(), Some(0.0));
        line[2..6].fill(Colour::Hand);
        let away = Percept::of(&line, Colour::Cylinder).facing().unwrap();
        assert!((away - std::f32::consts::PI).abs() < 1e-6);
    }
}
