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

/// One random-walk step on the sphere: a Gaussian step of scale `sigma` in the tangent
/// space at `x` (the ambient Gaussian with its radial part removed), then renormalised
/// back onto the sphere. The proposal is symmetric, so Metropolis needs no Hastings factor.
pub fn tangent_step<R: Rng + ?Sized>(x: &[f64], sigma: f64, rng: &mut R, out: &mut [f64]) {
    let mut radial = 0.0;
    for (o, xi) in out.iter_mut().zip(x) {
        let g: f64 = StandardNormal.sample(rng);
        *o = g;
        radial += g * xi;
    }
    let mut norm2 = 0.0;
    for (o, xi) in out.iter_mut().zip(x) {
        *o = xi + sigma * (*o - radial * xi);
        norm2 += *o * *o;
    }
    let inv = 1.0 / norm2.sqrt();
    for o in out.iter_mut() {
        *o *= inv;
    }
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
    fn tangent_steps_stay_on_the_sphere_and_scale_with_sigma() {
        let mut rng = rng_from_seed(2);
        let x = uniform_point(10, &mut rng);
        let mut out = vec![0.0; 10];
        let mut small = 0.0;
        let mut large = 0.0;
        for _ in 0..200 {
            tangent_step(x.as_slice(), 0.01, &mut rng, &mut out);
            assert!((out.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
            small += geodesic(x.as_slice(), &out);
            tangent_step(x.as_slice(), 0.1, &mut rng, &mut out);
            large += geodesic(x.as_slice(), &out);
        }
        assert!(large > 5.0 * small);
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
