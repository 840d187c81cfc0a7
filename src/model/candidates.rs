//! Candidate hover points of one cluster (paper section II-D, spec "Candidate hover points").
//!
//! The disk of radius R* around the head is covered by its bounding square, cut into
//! `cells x cells` equal cells; each candidate is the exact centroid of a cell's intersection with
//! the disk. The area and first moments of a rectangle-disk intersection are integrated in closed
//! form, piece by piece between the abscissae where the chord meets a cell edge.

use nalgebra::Vector2;

/// Candidate offsets from the head (head frame: origin at the head, axes of the map), row-major
/// with rows along +y and columns along +x, starting at the south-west cell.
pub(crate) fn candidate_offsets(radius_m: f64, cells_per_side: u32) -> Vec<Vector2<f64>> {
    let cells = cells_per_side as usize;
    let side_m = 2.0 * radius_m / cells as f64;
    let edge = |i: usize| -radius_m + i as f64 * side_m;
    let mut offsets = Vec::with_capacity(cells * cells);
    for row in 0..cells {
        for col in 0..cells {
            let cell = Rect {
                x0: edge(col),
                x1: edge(col + 1),
                y0: edge(row),
                y1: edge(row + 1),
            };
            let moments = disk_intersection_moments(radius_m, &cell);
            // With at most 6 cells per side (checked in `Params::validate`) no cell misses the disk.
            debug_assert!(moments.area > 0.0);
            offsets.push(Vector2::new(
                moments.x_moment / moments.area,
                moments.y_moment / moments.area,
            ));
        }
    }
    offsets
}

#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Moments {
    area: f64,
    x_moment: f64,
    y_moment: f64,
}

/// Area and first moments of the intersection of a rectangle with the disk of radius `r`
/// centred at the origin.
fn disk_intersection_moments(r: f64, rect: &Rect) -> Moments {
    let a = rect.x0.max(-r);
    let b = rect.x1.min(r);
    if a >= b {
        return Moments::default();
    }
    // Inside a piece, the upper bound of the chord is either y1 or the circle, and the lower
    // bound either y0 or the circle: the pieces end where the circle crosses y0 or y1.
    let mut breaks = vec![a, b];
    for y in [rect.y0, rect.y1] {
        if y.abs() < r {
            let x = (r * r - y * y).sqrt();
            breaks.extend([-x, x].into_iter().filter(|&x| x > a && x < b));
        }
    }
    breaks.sort_by(f64::total_cmp);
    let mut total = Moments::default();
    for piece in breaks.windows(2) {
        let (lo_x, hi_x) = (piece[0], piece[1]);
        let mid = 0.5 * (lo_x + hi_x);
        let circle = (r * r - mid * mid).sqrt();
        let upper = if rect.y1 < circle {
            Bound::Line(rect.y1)
        } else {
            Bound::UpperCircle
        };
        let lower = if rect.y0 > -circle {
            Bound::Line(rect.y0)
        } else {
            Bound::LowerCircle
        };
        if upper.at(mid, r) <= lower.at(mid, r) {
            continue;
        }
        total.area += upper.integral(r, lo_x, hi_x) - lower.integral(r, lo_x, hi_x);
        total.x_moment += upper.x_integral(r, lo_x, hi_x) - lower.x_integral(r, lo_x, hi_x);
        total.y_moment +=
            0.5 * (upper.square_integral(r, lo_x, hi_x) - lower.square_integral(r, lo_x, hi_x));
    }
    total
}

/// One bound y(x) of the chord inside a piece.
#[derive(Debug, Clone, Copy)]
enum Bound {
    Line(f64),
    UpperCircle,
    LowerCircle,
}

impl Bound {
    fn at(self, x: f64, r: f64) -> f64 {
        match self {
            Bound::Line(y) => y,
            Bound::UpperCircle => (r * r - x * x).max(0.0).sqrt(),
            Bound::LowerCircle => -(r * r - x * x).max(0.0).sqrt(),
        }
    }

    fn sign(self) -> f64 {
        match self {
            Bound::LowerCircle => -1.0,
            _ => 1.0,
        }
    }

    /// Integral of y(x) over [a, b].
    fn integral(self, r: f64, a: f64, b: f64) -> f64 {
        // d/dx (x s + r^2 asin(x / r)) / 2 = s with s = sqrt(r^2 - x^2).
        let primitive = |x: f64| {
            let s = (r * r - x * x).max(0.0).sqrt();
            0.5 * (x * s + r * r * (x / r).clamp(-1.0, 1.0).asin())
        };
        match self {
            Bound::Line(y) => y * (b - a),
            _ => self.sign() * (primitive(b) - primitive(a)),
        }
    }

    /// Integral of x y(x) over [a, b].
    fn x_integral(self, r: f64, a: f64, b: f64) -> f64 {
        let primitive = |x: f64| -(r * r - x * x).max(0.0).powf(1.5) / 3.0;
        match self {
            Bound::Line(y) => y * 0.5 * (b * b - a * a),
            _ => self.sign() * (primitive(b) - primitive(a)),
        }
    }

    /// Integral of y(x)^2 over [a, b].
    fn square_integral(self, r: f64, a: f64, b: f64) -> f64 {
        match self {
            Bound::Line(y) => y * y * (b - a),
            _ => r * r * (b - a) - (b * b * b - a * a * a) / 3.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 440.5606;

    /// Centroid by brute-force midpoint sampling, to check the closed form independently.
    fn sampled_centroid(rect: &Rect, r: f64) -> Vector2<f64> {
        let n = 2000;
        let (mut area, mut sx, mut sy) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let x = rect.x0 + (i as f64 + 0.5) / n as f64 * (rect.x1 - rect.x0);
                let y = rect.y0 + (j as f64 + 0.5) / n as f64 * (rect.y1 - rect.y0);
                if x * x + y * y <= r * r {
                    area += 1.0;
                    sx += x;
                    sy += y;
                }
            }
        }
        Vector2::new(sx / area, sy / area)
    }

    #[test]
    fn twenty_five_candidates_inside_the_disk() {
        let offsets = candidate_offsets(R, 5);
        assert_eq!(offsets.len(), 25);
        for offset in &offsets {
            assert!(offset.norm() < R);
        }
    }

    #[test]
    fn inner_cells_give_cell_centres() {
        let offsets = candidate_offsets(R, 5);
        let side = 2.0 * R / 5.0;
        // The centre cell and its four neighbours lie wholly inside the disk.
        for (row, col) in [(2, 2), (1, 2), (2, 1), (3, 2), (2, 3)] {
            let expected = Vector2::new(
                -R + (col as f64 + 0.5) * side,
                -R + (row as f64 + 0.5) * side,
            );
            assert!((offsets[row * 5 + col] - expected).norm() < 1e-9);
        }
    }

    #[test]
    fn boundary_cells_match_sampled_centroids() {
        let side = 2.0 * R / 5.0;
        let offsets = candidate_offsets(R, 5);
        for (row, col) in [(0, 0), (0, 2), (4, 1), (3, 4), (1, 0)] {
            let rect = Rect {
                x0: -R + col as f64 * side,
                x1: -R + (col + 1) as f64 * side,
                y0: -R + row as f64 * side,
                y1: -R + (row + 1) as f64 * side,
            };
            let sampled = sampled_centroid(&rect, R);
            // The sampled centroid itself is only good to about a quarter metre here.
            assert!(
                (offsets[row * 5 + col] - sampled).norm() < 0.25,
                "cell ({row},{col}): {} vs {}",
                offsets[row * 5 + col],
                sampled
            );
        }
    }

    #[test]
    fn cells_tile_the_disk_exactly() {
        for cells in 1..=6 {
            let side = 2.0 * R / cells as f64;
            let mut area = 0.0;
            let mut x_moment = 0.0;
            for row in 0..cells {
                for col in 0..cells {
                    let rect = Rect {
                        x0: -R + col as f64 * side,
                        x1: -R + (col + 1) as f64 * side,
                        y0: -R + row as f64 * side,
                        y1: -R + (row + 1) as f64 * side,
                    };
                    let m = disk_intersection_moments(R, &rect);
                    area += m.area;
                    x_moment += m.x_moment;
                }
            }
            let disk = std::f64::consts::PI * R * R;
            assert!(
                (area - disk).abs() < 1e-9 * disk,
                "{cells}: {area} vs {disk}"
            );
            assert!(x_moment.abs() < 1e-6 * disk * R);
        }
    }

    #[test]
    fn a_single_cell_has_the_head_as_centroid() {
        let offsets = candidate_offsets(R, 1);
        assert_eq!(offsets.len(), 1);
        assert!(offsets[0].norm() < 1e-9);
    }

    #[test]
    fn centroids_are_symmetric() {
        let offsets = candidate_offsets(R, 5);
        for row in 0..5 {
            for col in 0..5 {
                let a = offsets[row * 5 + col];
                let mirrored = offsets[row * 5 + (4 - col)];
                assert!((a.x + mirrored.x).abs() < 1e-9 && (a.y - mirrored.y).abs() < 1e-9);
                let transposed = offsets[col * 5 + row];
                assert!((a.x - transposed.y).abs() < 1e-9 && (a.y - transposed.x).abs() < 1e-9);
            }
        }
    }
}
