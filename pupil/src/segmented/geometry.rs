//! Exact plane geometry for the analytic open areas of segmented pupils: convex polygons
//! clipped by half-planes (Sutherland-Hodgman), their area (shoelace), their area inside a
//! disc centred on the origin (the signed disc-triangle sum over edges) and the distance from a
//! point to a polygon. Polygons are counter-clockwise vertex lists.

/// A point or vector of the pupil plane.
pub(crate) type Point = (f64, f64);

fn cross(a: Point, b: Point) -> f64 {
    a.0 * b.1 - a.1 * b.0
}

fn dot(a: Point, b: Point) -> f64 {
    a.0 * b.0 + a.1 * b.1
}

/// The regular hexagon of inradius `inradius` centred at `centre` whose vertices lie at the
/// angles `first_vertex + k 60 deg` (radians), counter-clockwise.
pub(crate) fn hexagon(centre: Point, inradius: f64, first_vertex: f64) -> Vec<Point> {
    let circumradius = inradius * 2.0 / 3f64.sqrt();
    (0..6)
        .map(|k| {
            let t = first_vertex + k as f64 * std::f64::consts::FRAC_PI_3;
            (
                centre.0 + circumradius * t.cos(),
                centre.1 + circumradius * t.sin(),
            )
        })
        .collect()
}

/// The part of `poly` where `normal . p < limit` (Sutherland-Hodgman against one half-plane).
pub(crate) fn clip(poly: &[Point], normal: Point, limit: f64) -> Vec<Point> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for (i, &a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let (da, db) = (dot(normal, a) - limit, dot(normal, b) - limit);
        if da < 0.0 {
            out.push(a);
        }
        if (da < 0.0) != (db < 0.0) {
            let t = da / (da - db);
            out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        }
    }
    out
}

/// Area of a counter-clockwise polygon (shoelace formula); 0 for fewer than 3 vertices.
pub(crate) fn area(poly: &[Point]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    0.5 * (0..poly.len())
        .map(|i| cross(poly[i], poly[(i + 1) % poly.len()]))
        .sum::<f64>()
}

/// Area of `poly` inside the disc of radius `r` centred on the origin: the sum over edges
/// `(a, b)` of the signed area of the disc intersected with the triangle `(0, a, b)`, each edge
/// split where it crosses the circle; a piece inside the circle adds its triangle
/// `cross(p, q) / 2`, a piece outside adds its circular sector `r^2 angle(p, q) / 2`.
pub(crate) fn area_in_disc(poly: &[Point], r: f64) -> f64 {
    if poly.len() < 3 || r <= 0.0 {
        return 0.0;
    }
    let piece = |p: Point, q: Point| {
        let m = (0.5 * (p.0 + q.0), 0.5 * (p.1 + q.1));
        if dot(m, m) < r * r {
            0.5 * cross(p, q)
        } else {
            0.5 * r * r * cross(p, q).atan2(dot(p, q))
        }
    };
    let mut total = 0.0;
    for (i, &a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        let d = (b.0 - a.0, b.1 - a.1);
        // |a + t d|^2 = r^2: t^2 |d|^2 + 2 t a.d + |a|^2 - r^2 = 0.
        let (qa, qb, qc) = (dot(d, d), 2.0 * dot(a, d), dot(a, a) - r * r);
        let disc = qb * qb - 4.0 * qa * qc;
        let mut cuts = vec![0.0];
        if qa > 0.0 && disc > 0.0 {
            let s = disc.sqrt();
            for t in [(-qb - s) / (2.0 * qa), (-qb + s) / (2.0 * qa)] {
                if t > 0.0 && t < 1.0 {
                    cuts.push(t);
                }
            }
        }
        cuts.push(1.0);
        for w in cuts.windows(2) {
            let p = (a.0 + w[0] * d.0, a.1 + w[0] * d.1);
            let q = (a.0 + w[1] * d.0, a.1 + w[1] * d.1);
            total += piece(p, q);
        }
    }
    total
}

/// Distance from `p` to the convex counter-clockwise polygon `poly` (0 inside).
pub(crate) fn distance_to(poly: &[Point], p: Point) -> f64 {
    let n = poly.len();
    let inside = (0..n).all(|i| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        cross((b.0 - a.0, b.1 - a.1), (p.0 - a.0, p.1 - a.1)) >= 0.0
    });
    if inside {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let d = (b.0 - a.0, b.1 - a.1);
            let t = (dot((p.0 - a.0, p.1 - a.1), d) / dot(d, d)).clamp(0.0, 1.0);
            let c = (a.0 + t * d.0, a.1 + t * d.1);
            ((p.0 - c.0).powi(2) + (p.1 - c.1).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn hexagon_area_and_disc_limits() {
        let h = hexagon((0.3, -0.2), 0.5, 0.0);
        // A regular hexagon of inradius a has area 2 sqrt(3) a^2.
        assert!((area(&h) - 2.0 * 3f64.sqrt() * 0.25).abs() < 1e-15);
        // A disc containing it gives the whole hexagon; a tiny disc inside it gives pi r^2.
        assert!((area_in_disc(&h, 10.0) - area(&h)).abs() < 1e-14);
        let centred = hexagon((0.0, 0.0), 0.5, 0.3);
        assert!((area_in_disc(&centred, 0.1) - PI * 0.01).abs() < 1e-15);
        // The unit disc lies inside the square [-1, 1]^2: pi.
        let sq = vec![(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        assert!((area_in_disc(&sq, 1.0) - PI).abs() < 1e-14);
        // Half-plane x < 0 of that disc-square overlap: pi / 2.
        let half = clip(&sq, (1.0, 0.0), 0.0);
        assert!((area(&half) - 2.0).abs() < 1e-15);
        assert!((area_in_disc(&half, 1.0) - PI / 2.0).abs() < 1e-14);
        assert_eq!(distance_to(&sq, (0.5, 0.5)), 0.0);
        assert!((distance_to(&sq, (3.0, 0.0)) - 2.0).abs() < 1e-15);
    }
}
