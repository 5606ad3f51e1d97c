//! Seeing beliefs on `S^{d-1}` in two dimensions: the arithmetic behind the belief map and
//! the paper's Fig. 3 (§4.2, "When the two coincide").
//!
//! * A [`Plane`] is an orthonormal pair `(u, v)`; a point `x` is drawn at `(u·x, v·x)`,
//!   its orthogonal projection onto `span(u, v)`, so every particle lands in the unit disc
//!   and a point of the plane keeps its length.
//!   - [`Plane::target_mean`]: `u = x*`, `v` the learner mean's part orthogonal to `x*`,
//!     normalised (Gram–Schmidt). Then `x*` lands at `(1, 0)` and the learner mean `x̄` at
//!     `(x̄·x*, |x̄ − (x̄·x*) x*|)`: its angle to `x*` and its length are true.
//!   - [`Plane::pca`]: the top two eigenvectors of the covariance of the pooled point sets
//!     (each set weighted equally), the plane in which the beliefs together spread most.
//! * The *trace* of a constraint boundary `{x : a·x = 0}` on a plane is its intersection
//!   with the plane, the line through the origin orthogonal to `(a·u, a·v)`
//!   ([`Plane::trace`]), drawn as the chord of the unit disc.
//! * For `d = 3`, an [`Orthographic`] view of the sphere from the direction
//!   `w = (cos p cos y, cos p sin y, sin p)` (yaw `y`, pitch `p`): screen axes
//!   `r = (−sin y, cos y, 0)` and `t = w × r`, so `x ↦ (r·x, t·x)` with depth `w·x`
//!   (positive on the near hemisphere). A boundary `a·x = 0` is a great circle,
//!   `cos θ e₁ + sin θ e₂` for an orthonormal basis `(e₁, e₂)` of `a^⊥`
//!   ([`great_circle`]).

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Vectors shorter than this are treated as zero (no direction).
const TINY: f64 = 1e-9;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn unit(v: Vec<f64>) -> Option<Vec<f64>> {
    let n = dot(&v, &v).sqrt();
    (n > TINY).then(|| v.into_iter().map(|x| x / n).collect())
}

/// `v` minus its components along the unit vectors `basis`, normalised (`None` if nothing
/// is left).
fn orthonormal_to(v: &[f64], basis: &[&[f64]]) -> Option<Vec<f64>> {
    let mut w = v.to_vec();
    for b in basis {
        let c = dot(&w, b);
        w.iter_mut().zip(b.iter()).for_each(|(x, y)| *x -= c * y);
    }
    unit(w)
}

/// An orthonormal pair `(u, v)` spanning the plane a map is drawn on.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    pub u: Vec<f64>,
    pub v: Vec<f64>,
}

impl Plane {
    /// The plane of `x*` and the learner mean `mean` (see the module docs); `None` when
    /// `x*` is zero or the mean is parallel to it (then no second axis is defined).
    pub fn target_mean(target: &[f64], mean: &[f64]) -> Option<Plane> {
        let u = unit(target.to_vec())?;
        let v = orthonormal_to(mean, &[&u])?;
        Some(Plane { u, v })
    }

    /// The PCA plane of the point sets `clouds` (each a list of points, weighted equally
    /// within a set and each set weighted equally): the top two eigenvectors of the pooled
    /// covariance `Σ_s ½ Σ_i (1/n_s) (x_i − μ)(x_i − μ)ᵀ`, `μ` the pooled mean. `None`
    /// without points or below two dimensions.
    pub fn pca(clouds: &[&[Vec<f64>]]) -> Option<Plane> {
        let sets: Vec<&[Vec<f64>]> = clouds.iter().copied().filter(|c| !c.is_empty()).collect();
        let d = sets.first()?.first()?.len();
        if d < 2 {
            return None;
        }
        let share = 1.0 / sets.len() as f64;
        let mut mean = vec![0.0; d];
        let mut second = DMatrix::<f64>::zeros(d, d);
        for set in &sets {
            let w = share / set.len() as f64;
            for x in set.iter() {
                let xv = DVector::from_column_slice(x);
                second += w * &xv * xv.transpose();
                mean.iter_mut().zip(x).for_each(|(m, xi)| *m += w * xi);
            }
        }
        let mv = DVector::from_column_slice(&mean);
        let cov = second - &mv * mv.transpose();
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let col = |k: usize| eig.eigenvectors.column(order[k]).iter().copied().collect();
        let u: Vec<f64> = col(0);
        let v = orthonormal_to(&col(1), &[&u])?;
        Some(Plane { u: unit(u)?, v })
    }

    /// Where `x` is drawn: `(u·x, v·x)`.
    pub fn project(&self, x: &[f64]) -> (f64, f64) {
        (dot(&self.u, x), dot(&self.v, x))
    }

    /// The trace of the boundary `a·x = 0` on this plane, as the chord of the unit disc
    /// from `−e` to `e` with `e = (−a·v, a·u)/|(a·u, a·v)|`; `None` when `a` is orthogonal
    /// to the plane (the whole plane lies on the boundary).
    pub fn trace(&self, a: &[f64]) -> Option<[(f64, f64); 2]> {
        let (au, av) = self.project(a);
        let n = au.hypot(av);
        (n > TINY).then(|| {
            let e = (-av / n, au / n);
            [(-e.0, -e.1), e]
        })
    }
}

/// An orthographic view of the sphere `S²` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orthographic {
    /// Rotation about the vertical axis, radians.
    pub yaw: f64,
    /// Elevation of the viewer above the equator, radians, within `[−π/2, π/2]`.
    pub pitch: f64,
}

impl Orthographic {
    /// The view looking at the sphere from direction `w` (so `w` is drawn at the centre).
    pub fn facing(w: &[f64]) -> Orthographic {
        let n = dot(w, w).sqrt().max(TINY);
        Orthographic {
            yaw: w[1].atan2(w[0]),
            pitch: (w[2] / n).clamp(-1.0, 1.0).asin(),
        }
    }

    /// The screen axes `r` (right), `t` (up) and the direction toward the viewer `w`.
    pub fn axes(&self) -> [[f64; 3]; 3] {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let w = [cp * cy, cp * sy, sp];
        let r = [-sy, cy, 0.0];
        // t = w × r
        let t = [
            w[1] * r[2] - w[2] * r[1],
            w[2] * r[0] - w[0] * r[2],
            w[0] * r[1] - w[1] * r[0],
        ];
        [r, t, w]
    }

    /// Where `x` is drawn, and its depth (`> 0` on the hemisphere facing the viewer).
    pub fn project(&self, x: &[f64]) -> (f64, f64, f64) {
        let [r, t, w] = self.axes();
        (dot(&r, x), dot(&t, x), dot(&w, x))
    }

    /// The view turned by `dyaw` and `dpitch` radians (the pitch held within the poles).
    pub fn turned(self, dyaw: f64, dpitch: f64) -> Orthographic {
        let half = std::f64::consts::FRAC_PI_2;
        Orthographic {
            yaw: (self.yaw + dyaw).rem_euclid(std::f64::consts::TAU),
            pitch: (self.pitch + dpitch).clamp(-half, half),
        }
    }
}

/// `n` points of the great circle `{x ∈ S² : a·x = 0}`, evenly spaced (empty for `a = 0`).
pub fn great_circle(a: &[f64], n: usize) -> Vec<[f64; 3]> {
    let Some(a) = unit(a.to_vec()) else {
        return Vec::new();
    };
    // A first axis orthogonal to a: from the coordinate axis least aligned with it.
    let k = (0..3)
        .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
        .unwrap_or(0);
    let mut ek = [0.0; 3];
    ek[k] = 1.0;
    let Some(e1) = orthonormal_to(&ek, &[&a]) else {
        return Vec::new();
    };
    let e2 = [
        a[1] * e1[2] - a[2] * e1[1],
        a[2] * e1[0] - a[0] * e1[2],
        a[0] * e1[1] - a[1] * e1[0],
    ];
    (0..n)
        .map(|i| {
            let (s, c) = (std::f64::consts::TAU * i as f64 / n as f64).sin_cos();
            [0, 1, 2].map(|j| c * e1[j] + s * e2[j])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12
    }

    #[test]
    fn target_and_mean_land_where_the_arithmetic_says() {
        let target = [0.6, 0.0, 0.8, 0.0];
        let mean = [0.3, 0.4, 0.1, -0.2];
        let p = Plane::target_mean(&target, &mean).unwrap();
        assert!(close(p.project(&target), (1.0, 0.0)));
        let along = dot(&mean, &target);
        let norm2 = dot(&mean, &mean);
        let expected = (along, (norm2 - along * along).sqrt());
        assert!(close(p.project(&mean), expected), "{:?}", p.project(&mean));
        // The plane keeps a vector in it at its length, and the pair is orthonormal.
        assert!((dot(&p.u, &p.v)).abs() < 1e-12);
        assert!((dot(&p.v, &p.v) - 1.0).abs() < 1e-12);
        // No plane when the mean is parallel to x*.
        assert!(Plane::target_mean(&target, &[1.2, 0.0, 1.6, 0.0]).is_none());
    }

    #[test]
    fn the_pca_plane_holds_the_spread() {
        // Points spread along e1 (widely) and e3 (less), none along e2 or e4.
        let a: Vec<Vec<f64>> = (0..20)
            .map(|i| {
                let s = i as f64 / 19.0 * 2.0 - 1.0;
                vec![s, 0.0, 0.1 * s * s, 0.0]
            })
            .collect();
        let b: Vec<Vec<f64>> = a.iter().map(|x| vec![-x[0], 0.0, -x[2], 0.0]).collect();
        let p = Plane::pca(&[&a, &b]).unwrap();
        assert!(p.u[0].abs() > 0.999, "{:?}", p.u);
        assert!(p.v[2].abs() > 0.999, "{:?}", p.v);
        assert!(p.u[1].abs() < 1e-9 && p.v[3].abs() < 1e-9);
        assert!(Plane::pca(&[&[]]).is_none());
    }

    #[test]
    fn a_trace_is_the_boundary_within_the_plane() {
        let p = Plane {
            u: vec![1.0, 0.0, 0.0],
            v: vec![0.0, 1.0, 0.0],
        };
        let a = [1.0, 1.0, 0.5];
        let [e0, e1] = p.trace(&a).unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(close(e1, (-h, h)) && close(e0, (h, -h)), "{e0:?} {e1:?}");
        // Both ends are on the boundary: a·(u e.0 + v e.1) = 0.
        assert!((a[0] * e1.0 + a[1] * e1.1).abs() < 1e-12);
        assert!(p.trace(&[0.0, 0.0, 1.0]).is_none());
    }

    #[test]
    fn the_orthographic_view_faces_its_direction() {
        let w = [0.3, -0.5, 0.8];
        let n = dot(&w, &w).sqrt();
        let view = Orthographic::facing(&w);
        let (x, y, depth) = view.project(&w.map(|c| c / n));
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12 && (depth - 1.0).abs() < 1e-12);
        // The screen axes are orthonormal and right-handed (r × t = w).
        let [r, t, ww] = view.axes();
        assert!(dot(&r, &t).abs() < 1e-12 && (dot(&r, &r) - 1.0).abs() < 1e-12);
        let cross = [
            r[1] * t[2] - r[2] * t[1],
            r[2] * t[0] - r[0] * t[2],
            r[0] * t[1] - r[1] * t[0],
        ];
        assert!((dot(&cross, &ww) - 1.0).abs() < 1e-12);
        // The north pole is straight up from the equator.
        let eq = Orthographic {
            yaw: 0.0,
            pitch: 0.0,
        };
        assert!(close(
            (
                eq.project(&[0.0, 0.0, 1.0]).0,
                eq.project(&[0.0, 0.0, 1.0]).1
            ),
            (0.0, 1.0)
        ));
        assert_eq!(eq.turned(0.0, 9.0).pitch, std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn great_circles_lie_on_the_boundary() {
        let a = [0.2, -0.7, 0.4];
        let pts = great_circle(&a, 36);
        assert_eq!(pts.len(), 36);
        for p in &pts {
            assert!(dot(p, &a).abs() < 1e-12);
            assert!((dot(p, p) - 1.0).abs() < 1e-12);
        }
        assert!(great_circle(&[0.0; 3], 8).is_empty());
    }
}
