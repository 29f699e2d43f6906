//! Level 0, image processing (seed 001 §3.3.2, Fig. 9; fixed code): from one scan line, the
//! width `W` (pixels) and the offset `D` of the centre from the image centre (pixels,
//! positive to the right) of the hand and of the object, and whether each is in view (`B`).
//! The object is the cylinder until the hand holds it, then the goal (level 3 says which).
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
}

impl Percept {
    /// Processes a scan line, looking for the hand and for `object`.
    pub fn of(line: &[Colour], object: Colour) -> Percept {
        let (w_hand, d_hand) = blob(line, Colour::Hand);
        let (w_obj, d_obj) = blob(line, object);
        Percept { w_hand, d_hand, w_obj, d_obj, b_hand: w_hand > 0.0, b_obj: w_obj > 0.0 }
    }

    /// The same from the pixel counts of the hand, the cylinder and the goal post
    /// ([`evojit_sim::eyehand::EyeHand::blobs`]) in a line of `pixels`: what the trials use,
    /// since it needs no drawing.
    pub fn of_blobs(blobs: &[Blob; 3], object: Colour, pixels: usize) -> Percept {
        let pick = |b: &Blob| {
            if b.pixels == 0 || b.first == 0 || b.last + 1 == pixels {
                return (0.0, 0.0);
            }
            let centre = b.index_sum as f32 / b.pixels as f32 + 0.5;
            (b.pixels as f32, centre - pixels as f32 / 2.0)
        };
        let (w_hand, d_hand) = pick(&blobs[0]);
        let (w_obj, d_obj) = pick(&blobs[if object == Colour::Goal { 2 } else { 1 }]);
        Percept { w_hand, d_hand, w_obj, d_obj, b_hand: w_hand > 0.0, b_obj: w_obj > 0.0 }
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

/// Names of [`Percept::inputs`].
pub const INPUTS: [&str; 6] = ["W_hand", "D_hand", "W_obj", "D_obj", "B_hand", "B_obj"];

/// Width and centre offset of the pixels of `colour` (0, 0 when none).
fn blob(line: &[Colour], colour: Colour) -> (f32, f32) {
    let (mut n, mut sum) = (0usize, 0usize);
    for (k, &c) in line.iter().enumerate() {
        if c == colour {
            n += 1;
            sum += k;
        }
    }
    if n == 0 || line.first() == Some(&colour) || line.last() == Some(&colour) {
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
    }
}
