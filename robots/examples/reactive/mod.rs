//! The hand-written reactive controllers that `khepera_reactive` scores and
//! `khepera_direct_probe` sets beside evolved ones: the 8 IR readings in, (left, right) motor
//! levels out.

/// A controller: IR readings to motor levels.
pub type Policy = fn(&[u16; 8]) -> (i8, i8);

fn front(s: &[u16; 8]) -> u32 {
    s[1..5].iter().map(|&v| v as u32).sum()
}

/// Name and controller; "always forward" first (the one the probes compare with).
pub const POLICIES: [(&str, Policy); 6] = [
    ("always forward", |_| (8, 8)),
    ("forward, stop at walls", |s| if front(s) > 150 { (0, 0) } else { (8, 8) }),
    ("forward, back at walls", |s| if front(s) > 150 { (-7, -7) } else { (8, 8) }),
    ("forward, spin at walls", |s| if front(s) > 150 { (8, -7) } else { (8, 8) }),
    ("forward, spin away", |s| {
        let (l, r) =
            (s[0] as u32 + s[1] as u32 + s[2] as u32, s[3] as u32 + s[4] as u32 + s[5] as u32);
        if l + r < 150 {
            (8, 8)
        } else if l > r {
            (8, -7)
        } else {
            (-7, 8)
        }
    }),
    ("Braitenberg", |s| {
        let l = (s[0] as i32 + s[1] as i32 + s[2] as i32) / 60;
        let r = (s[3] as i32 + s[4] as i32 + s[5] as i32) / 60;
        ((8 - r + l / 2).clamp(-7, 8) as i8, (8 - l + r / 2).clamp(-7, 8) as i8)
    }),
];
