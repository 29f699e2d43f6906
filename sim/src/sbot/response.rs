//! Response curves of the s-bot's IR proximity and ambient-light sensors.
//!
//! The thesis reads IR values from a file of measurements of a real s-bot sensor at several
//! distances and angles from a flat obstacle (§3.3.5.1); that file is not published, so
//! [`IR_TABLE`] is our table of the same form: a reading in [0, 1] per distance (rows, as a
//! fraction of `ir_range`) and angle between the sensor's axis and the obstacle (columns),
//! shaped like the s-bot's short-range sensors (saturated at contact, a fast fall with
//! distance, the side of the emission lobe weaker than its axis). Between grid points the
//! reading is interpolated bilinearly. Noise is applied by the caller.

/// Row positions: distance as a fraction of the sensor's range.
pub const IR_DISTANCES: [f64; 8] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0];
/// Column positions: angle (degrees) between the sensor axis and the direction of the hit.
pub const IR_ANGLES: [f64; 5] = [0.0, 22.5, 45.0, 67.5, 90.0];
/// Reading at (distance, angle); the last row (the range) and column (side-on) are 0.
pub const IR_TABLE: [[f64; 5]; 8] = [
    [1.00, 0.92, 0.70, 0.38, 0.0],
    [0.82, 0.75, 0.57, 0.31, 0.0],
    [0.58, 0.53, 0.40, 0.22, 0.0],
    [0.40, 0.37, 0.28, 0.15, 0.0],
    [0.27, 0.25, 0.19, 0.10, 0.0],
    [0.12, 0.11, 0.08, 0.05, 0.0],
    [0.04, 0.04, 0.03, 0.02, 0.0],
    [0.00, 0.00, 0.00, 0.00, 0.0],
];

/// Position of `x` in the sorted `grid`: (lower index, weight of the upper one), clamped.
fn locate(grid: &[f64], x: f64) -> (usize, f64) {
    let last = grid.len() - 1;
    if x <= grid[0] {
        return (0, 0.0);
    }
    if x >= grid[last] {
        return (last - 1, 1.0);
    }
    let i = grid.partition_point(|&g| g <= x) - 1;
    (i, (x - grid[i]) / (grid[i + 1] - grid[i]))
}

/// Noise-free IR reading for an obstacle at `distance_fraction` of the range, seen at
/// `angle_deg` off the sensor axis.
pub fn ir_response(distance_fraction: f64, angle_deg: f64) -> f64 {
    let (i, u) = locate(&IR_DISTANCES, distance_fraction);
    let (j, v) = locate(&IR_ANGLES, angle_deg.abs());
    let t = &IR_TABLE;
    let top = t[i][j] * (1.0 - v) + t[i][j + 1] * v;
    let bottom = t[i + 1][j] * (1.0 - v) + t[i + 1][j + 1] * v;
    top * (1.0 - u) + bottom * u
}

/// Noise-free ambient-light contribution of one light at `distance` (m), `cos_angle` the
/// cosine between the sensor's facing and the direction to the light:
/// `max(0, cos) / (1 + (distance / half_distance)²)`, which is 1 facing a light at the sensor
/// and ½ facing one `half_distance` away. The lights hang above the arena, so nothing on the
/// floor shades them.
pub fn al_response(distance: f64, cos_angle: f64, half_distance: f64) -> f64 {
    cos_angle.max(0.0) / (1.0 + (distance / half_distance).powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_monotone_and_interpolates_its_grid() {
        for i in 0..IR_DISTANCES.len() {
            for j in 0..IR_ANGLES.len() {
                assert_eq!(ir_response(IR_DISTANCES[i], IR_ANGLES[j]), IR_TABLE[i][j]);
                if i > 0 {
                    assert!(IR_TABLE[i][j] <= IR_TABLE[i - 1][j]);
                }
                if j > 0 {
                    assert!(IR_TABLE[i][j] <= IR_TABLE[i][j - 1]);
                }
            }
        }
        let mid = ir_response(0.05, 0.0);
        assert!((mid - 0.91).abs() < 1e-12, "{mid}");
        assert_eq!(ir_response(1.5, 0.0), 0.0);
        assert_eq!(ir_response(0.0, -22.5), IR_TABLE[0][1]);
        assert!((al_response(0.5, 1.0, 0.5) - 0.5).abs() < 1e-12);
        assert_eq!(al_response(0.5, -0.2, 0.5), 0.0);
    }
}
