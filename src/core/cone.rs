//! Feasibility of a set of hard preference constraints, and an interior point of it.
//!
//! Hard constraints `a_j·x ≥ 0` (unit `a_j`) cut the sphere down to the spherical polytope
//! `{x ∈ S^{d-1} : A x ≥ 0}`. By minimax duality (Gordan's alternative),
//!
//! ```text
//!   max_{|x| ≤ 1} min_j a_j·x  =  min_{λ ∈ Δ} |Σ_j λ_j a_j|  =  |p*|,
//! ```
//!
//! where `p*` is the point of minimum norm in the convex hull `conv{a_j}`. So the set has
//! interior exactly when the origin is outside that hull, and then `x₀ = p*/|p*|` satisfies
//! every constraint with margin `a_j·x₀ ≥ |p*|` (the optimality condition of `p*` is
//! `a_j·p* ≥ |p*|²` for all `j`): it is the Chebyshev centre of the cone, the point furthest
//! from every cut. When `|p*| = 0` the constraints contradict each other.
//!
//! `p*` is found by Wolfe's (1976) minimum-norm-point algorithm, which is finite: it
//! maintains an affinely independent corral of constraint normals and the min-norm point of
//! their affine hull.

use nalgebra::{DMatrix, DVector};

/// The verdict on a set of hard constraints.
#[derive(Debug, Clone, PartialEq)]
pub enum Feasibility {
    /// The constraints have a common interior; `direction` satisfies each with at least
    /// `margin > 0`.
    Interior {
        direction: DVector<f64>,
        margin: f64,
    },
    /// No point satisfies all of them strictly (the origin is in the hull of the normals).
    Infeasible,
}

const TOL: f64 = 1e-12;
/// Below this hull distance the constraints are treated as contradictory: the feasible
/// cone, if any, is thinner than 1e-9 rad and no particle could be placed inside it.
const INFEASIBLE_BELOW: f64 = 1e-9;

/// Decides whether the hard constraints with unit normals `normals[j]` share an interior.
/// An empty set is feasible (any direction); `d` is the dimension.
pub fn feasibility(normals: &[&[f64]], d: usize) -> Feasibility {
    if normals.is_empty() {
        let mut direction = DVector::zeros(d);
        direction[0] = 1.0;
        return Feasibility::Interior {
            direction,
            margin: 1.0,
        };
    }
    let p = min_norm_point(normals, d);
    let norm = p.norm();
    if norm.is_nan() || norm <= INFEASIBLE_BELOW {
        return Feasibility::Infeasible;
    }
    let direction = p / norm;
    let margin = normals
        .iter()
        .map(|a| dot(a, direction.as_slice()))
        .fold(f64::INFINITY, f64::min);
    if margin > 0.0 {
        Feasibility::Interior { direction, margin }
    } else {
        Feasibility::Infeasible
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Wolfe's algorithm: the point of minimum Euclidean norm in `conv{normals}`.
fn min_norm_point(normals: &[&[f64]], d: usize) -> DVector<f64> {
    let point = |j: usize| DVector::from_column_slice(normals[j]);
    let combine = |corral: &[usize], lambda: &[f64]| {
        let mut x = DVector::zeros(d);
        for (&j, &l) in corral.iter().zip(lambda) {
            x.axpy(l, &point(j), 1.0);
        }
        x
    };
    let mut corral = vec![0usize];
    let mut lambda = vec![1.0];
    let mut x = point(0);
    // Each major cycle strictly lowers |x|, and there are finitely many corrals; the cap
    // only guards against floating-point stalls.
    for _ in 0..(50 * (normals.len() + d)) {
        let (j, min_proj) = (0..normals.len())
            .map(|j| (j, dot(normals[j], x.as_slice())))
            .fold(
                (0, f64::INFINITY),
                |best, c| if c.1 < best.1 { c } else { best },
            );
        if x.norm_squared() - min_proj <= TOL || corral.contains(&j) {
            break;
        }
        corral.push(j);
        lambda.push(0.0);
        while let Some(mu) = affine_min_norm(normals, &corral) {
            if mu.iter().all(|&m| m > TOL) {
                lambda = mu;
                break;
            }
            // Step from λ toward μ until the first coordinate hits zero, then drop it.
            let theta = lambda
                .iter()
                .zip(&mu)
                .filter(|(_, &m)| m <= TOL)
                .map(|(&l, &m)| l / (l - m))
                .fold(1.0_f64, f64::min);
            for (l, m) in lambda.iter_mut().zip(&mu) {
                *l = theta * m + (1.0 - theta) * *l;
            }
            let mut k = 0;
            while k < corral.len() {
                if lambda[k] <= TOL {
                    corral.remove(k);
                    lambda.remove(k);
                } else {
                    k += 1;
                }
            }
            if corral.is_empty() {
                break;
            }
            let total: f64 = lambda.iter().sum();
            lambda.iter_mut().for_each(|l| *l /= total);
        }
        x = combine(&corral, &lambda);
    }
    x
}

/// Coefficients `μ` (summing to 1) of the min-norm point of the affine hull of the corral:
/// solve the bordered system `[G 1; 1ᵀ 0] [μ; ν] = [0; 1]` with `G` the Gram matrix.
fn affine_min_norm(normals: &[&[f64]], corral: &[usize]) -> Option<Vec<f64>> {
    let k = corral.len();
    let mut m = DMatrix::zeros(k + 1, k + 1);
    for (r, &i) in corral.iter().enumerate() {
        for (c, &j) in corral.iter().enumerate() {
            m[(r, c)] = dot(normals[i], normals[j]);
        }
        m[(r, k)] = 1.0;
        m[(k, r)] = 1.0;
    }
    let mut rhs = DVector::zeros(k + 1);
    rhs[k] = 1.0;
    let sol = m.lu().solve(&rhs)?;
    let mu: Vec<f64> = sol.iter().take(k).copied().collect();
    mu.iter().all(|v| v.is_finite()).then_some(mu)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(normals: &[Vec<f64>]) -> Feasibility {
        let refs: Vec<&[f64]> = normals.iter().map(Vec::as_slice).collect();
        feasibility(&refs, normals[0].len())
    }

    #[test]
    fn opposite_constraints_are_infeasible() {
        assert_eq!(
            check(&[vec![1.0, 0.0], vec![-1.0, 0.0]]),
            Feasibility::Infeasible
        );
    }

    #[test]
    fn three_directions_around_the_origin_are_infeasible() {
        let s = 3f64.sqrt() / 2.0;
        let normals = [vec![1.0, 0.0, 0.0], vec![-0.5, s, 0.0], vec![-0.5, -s, 0.0]];
        assert_eq!(check(&normals), Feasibility::Infeasible);
    }

    #[test]
    fn the_interior_point_is_the_chebyshev_centre() {
        // Two constraints at ±45° from the y axis: the centre is the y axis, margin cos 45°.
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let Feasibility::Interior { direction, margin } =
            check(&[vec![r, r, 0.0], vec![-r, r, 0.0]])
        else {
            panic!("feasible set reported infeasible");
        };
        assert!((direction[1] - 1.0).abs() < 1e-12, "{direction}");
        assert!((margin - r).abs() < 1e-12);
    }

    #[test]
    fn many_constraints_true_of_one_point_are_feasible() {
        use crate::core::{rng::rng_from_seed, sphere::uniform_point};
        let mut rng = rng_from_seed(5);
        let target = uniform_point(12, &mut rng);
        let normals: Vec<Vec<f64>> = (0..200)
            .map(|_| {
                let a = uniform_point(12, &mut rng);
                let s = if a.dot(&target) >= 0.0 { 1.0 } else { -1.0 };
                (a * s).as_slice().to_vec()
            })
            .collect();
        let Feasibility::Interior { direction, margin } = check(&normals) else {
            panic!("feasible set reported infeasible");
        };
        assert!(margin > 0.0);
        for a in &normals {
            assert!(dot(a, direction.as_slice()) >= margin - 1e-12);
        }
    }
}
