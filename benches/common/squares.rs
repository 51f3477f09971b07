//! The obstacle field of `benches/obstacles.rs` and `benches/qp_solvers.rs` (included by
//! `#[path]`: each bench is its own crate).

use zonoplan::core::world::Obstacle;

/// `count` squares of side 8 cm, alternately left and right of the way, 12 cm apart in y.
pub fn squares(count: usize) -> Vec<Obstacle> {
    (0..count)
        .map(|i| {
            let x0 = if i % 2 == 0 { -0.38 } else { 0.45 };
            let y0 = 0.12 * (i / 2) as f64;
            let v = [
                [x0, y0],
                [x0 + 0.08, y0],
                [x0 + 0.08, y0 + 0.08],
                [x0, y0 + 0.08],
            ];
            Obstacle::polygon(&v, [0.0, 0.0]).expect("a square")
        })
        .collect()
}
