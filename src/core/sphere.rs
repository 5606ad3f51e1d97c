//! Points on the unit sphere `S^{d-1} ⊂ R^d`, where reward weights live (paper §3.1).
//!
//! A single point is a [`DVector`]; a cloud of `N` points is a `d × N` [`DMatrix`] whose
//! columns are the points, so projections of a whole cloud onto directions are one
//! matrix product.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::error::ModelError;

/// `v / |v|`, or an error when `v` is zero or not finite.
pub fn normalize(v: DVector<f64>) -> Result<DVector<f64>, ModelError> {
    let norm = v.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(ModelError::NotNormalisable);
    }
    Ok(v / norm)
}

/// A point drawn uniformly on `S^{d-1}`: a standard Gaussian vector, normalised
/// (the Gaussian is rotation invariant, so its direction is uniform).
pub fn uniform_point<R: Rng + ?Sized>(d: usize, rng: &mut R) -> DVector<f64> {
    loop {
        let g = gaussian_vector(d, rng);
        if let Ok(x) = normalize(g) {
            return x;
        }
    }
}

/// `n` points drawn uniformly on `S^{d-1}`, as the columns of a `d × n` matrix.
pub fn uniform_cloud<R: Rng + ?Sized>(d: usize, n: usize, rng: &mut R) -> DMatrix<f64> {
    let mut cloud = DMatrix::zeros(d, n);
    for mut col in cloud.column_iter_mut() {
        col.copy_from(&uniform_point(d, rng));
    }
    cloud
}

/// A vector of `d` independent standard normal draws.
pub fn gaussian_vector<R: Rng + ?Sized>(d: usize, rng: &mut R) -> DVector<f64> {
    DVector::from_fn(d, |_, _| StandardNormal.sample(rng))
}

/// Geodesic (great-circle) distance `arccos(x·y)` between unit vectors, computed as
/// `2·atan2(|x−y|, |x+y|)`, which is exact at 0 (identical points give 0.0) and stable near
/// 0 and π where `arccos` of a rounded dot product is not.
pub fn geodesic(x: &[f64], y: &[f64]) -> f64 {
    let (mut diff, mut sum) = (0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        diff += (a - b) * (a - b);
        sum += (a + b) * (a + b);
    }
    2.0 * diff.sqrt().atan2(sum.sqrt())
}

/// One random-walk step on the sphere, before it is renormalised: a Gaussian step of scale
/// `sigma` in the tangent space at the unit vector `x` (the ambient Gaussian
/// `g ~ N(0, I_d)`, given, with its radial part `(g·x) x` removed), `x + σ (g − (g·x) x)`.
/// The step is `y = (x + σ (g − (g·x) x)) / |x + σ (g − (g·x) x)|`; its density depends only
/// on the angle between `x` and `y`, so the proposal is symmetric and Metropolis needs no
/// Hastings factor.
#[inline]
pub fn tangent_direction(x: &[f64], sigma: f64, g: &[f64], out: &mut [f64]) {
    let radial = dot(g, x);
    for ((o, &xi), &gi) in out.iter_mut().zip(x).zip(g) {
        *o = xi + sigma * (gi - radial * xi);
    }
}

/// `a·b` with four running sums (lanes), so it vectorises instead of waiting on one chain of
/// additions.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let rest: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(p, q)| p * q)
        .sum();
    let mut lanes = [0.0; 4];
    for (p, q) in ca.zip(cb) {
        for l in 0..4 {
            lanes[l] += p[l] * q[l];
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + rest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rng::rng_from_seed;

    #[test]
    fn uniform_points_are_unit_and_centred() {
        let mut rng = rng_from_seed(1);
        let cloud = uniform_cloud(5, 4000, &mut rng);
        for col in cloud.column_iter() {
            assert!((col.norm() - 1.0).abs() < 1e-12);
        }
        let mean = cloud.column_mean();
        // Each coordinate of the mean has std 1/sqrt(d N) ≈ 0.007.
        assert!(mean.norm() < 0.04, "mean {}", mean.norm());
    }

    #[test]
    fn geodesic_is_exact_at_the_ends() {
        let x = [0.6, 0.8, 0.0];
        assert_eq!(geodesic(&x, &x), 0.0);
        let y = [-0.6, -0.8, 0.0];
        assert!((geodesic(&x, &y) - std::f64::consts::PI).abs() < 1e-15);
        let z = [0.0, 0.0, 1.0];
        assert!((geodesic(&x, &z) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn tangent_steps_are_tangent_and_scale_with_sigma() {
        let mut rng = rng_from_seed(2);
        let x = uniform_point(10, &mut rng);
        let mut out = vec![0.0; 10];
        let mut small = 0.0;
        let mut large = 0.0;
        let step = |sigma: f64, out: &mut Vec<f64>, rng: &mut crate::core::rng::TeachRng| {
            let g = gaussian_vector(10, rng);
            tangent_direction(x.as_slice(), sigma, g.as_slice(), out);
            // The step off x is orthogonal to x, so x·(x + σ t) = 1.
            assert!((dot(x.as_slice(), out) - 1.0).abs() < 1e-12);
            let y = normalize(DVector::from_column_slice(out)).unwrap();
            geodesic(x.as_slice(), y.as_slice())
        };
        for _ in 0..200 {
            small += step(0.01, &mut out, &mut rng);
            large += step(0.1, &mut out, &mut rng);
        }
        assert!(large > 5.0 * small);
        let a: Vec<f64> = (0..23).map(|i| (i as f64).sin()).collect();
        let b: Vec<f64> = (0..23).map(|i| (i as f64).cos()).collect();
        let naive: f64 = a.iter().zip(&b).map(|(p, q)| p * q).sum();
        assert!((dot(&a, &b) - naive).abs() < 1e-14);
    }
}

/// Serde for a vector as a plain list of numbers (`#[serde(with = "vector_list")]`), the
/// save format's "unit vectors".
pub mod vector_list {
    use nalgebra::DVector;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DVector<f64>, D::Error> {
        Ok(DVector::from_vec(Vec::deserialize(d)?))
    }

    /// The same for an optional vector (`null` for none).
    pub mod option {
        use nalgebra::DVector;
        use serde::{Deserialize, Deserializer, Serializer};

        pub fn serialize<S: Serializer>(v: &Option<DVector<f64>>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) => s.collect_seq(v.iter()),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(
            d: D,
        ) -> Result<Option<DVector<f64>>, D::Error> {
            Ok(Option::<Vec<f64>>::deserialize(d)?.map(DVector::from_vec))
        }
    }
}
