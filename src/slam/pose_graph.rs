//! A planar pose graph (Lu & Milios 1997; Grisetti et al., "A Tutorial on Graph-Based
//! SLAM", 2010): poses joined by measured relative motions, each with a diagonal
//! information, solved for the poses that best explain every measurement. The filter's
//! best path and the loops it recognised are one such graph ([`path_edges`]).
//!
//! Edge error, for poses `x_i`, `x_j` and measurement `z`:
//! `e = (R_iᵀ (t_j − t_i) − t_z, θ_j − θ_i − θ_z)`, and the cost `Σ eᵀ Ω e` is minimised
//! by Gauss–Newton, each normal system `H Δ = −b` solved by conjugate gradients with
//! `H` applied edge by edge (never formed) and preconditioned by its 3 × 3 diagonal
//! blocks. The first pose is held fixed (the gauge).

use crate::math::{normalize_angle, Pose2};

/// A measured motion from pose `from` to pose `to`, in `from`'s frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Index of the first pose.
    pub from: usize,
    /// Index of the second pose.
    pub to: usize,
    /// The motion measured.
    pub measured: Pose2,
    /// Standard deviations of the measurement (m, rad): translation (each axis), heading.
    pub sigma: [f64; 2],
}

/// Gauss–Newton steps at most; the loop stops earlier once a step moves no pose by more
/// than 10⁻⁶ m or rad.
pub const GAUSS_NEWTON_STEPS: usize = 20;
/// Conjugate-gradient iterations at most per step.
const CG_ITERATIONS: usize = 2000;
/// Relative residual at which conjugate gradients stop.
const CG_TOLERANCE: f64 = 1e-10;

/// The edges of a path as the filter walked it: each step's motion, its uncertainty
/// growing with the step (σ = 0.02 m + 2 % of the step's length; 0.005 rad + 0.01 rad
/// per metre), so that a correction is spread along the path in proportion to how far
/// the robot went.
pub fn path_edges(path: &[Pose2]) -> Vec<Edge> {
    path.windows(2)
        .enumerate()
        .map(|(k, w)| {
            let measured = w[0].between(&w[1]);
            let length = measured.translation_norm();
            Edge {
                from: k,
                to: k + 1,
                measured,
                sigma: [0.02 + 0.02 * length, 0.005 + 0.01 * length],
            }
        })
        .collect()
}

/// The poses that minimise `Σ eᵀ Ω e` over `edges`, starting from `poses` (pose 0 held).
pub fn optimize(poses: &[Pose2], edges: &[Edge]) -> Vec<Pose2> {
    let mut x = poses.to_vec();
    for _ in 0..GAUSS_NEWTON_STEPS {
        let linear: Vec<Linearised> = edges.iter().map(|e| Linearised::new(e, &x)).collect();
        let step = solve(&linear, x.len());
        let mut largest = 0.0f64;
        for (pose, d) in x.iter_mut().zip(&step) {
            *pose = Pose2::new(pose.x + d[0], pose.y + d[1], pose.theta + d[2]);
            largest = largest.max(d.iter().fold(0.0, |m, v| m.max(v.abs())));
        }
        if largest < 1e-6 {
            break;
        }
    }
    x
}

type Vec3 = [f64; 3];
type Mat3 = [[f64; 3]; 3];

/// One edge linearised at the current poses: `e + A Δ_i + B Δ_j`.
struct Linearised {
    from: usize,
    to: usize,
    error: Vec3,
    a: Mat3,
    b: Mat3,
    weight: Vec3,
}

impl Linearised {
    fn new(edge: &Edge, x: &[Pose2]) -> Self {
        let (pi, pj) = (x[edge.from], x[edge.to]);
        let (s, c) = pi.theta.sin_cos();
        let d = [pj.x - pi.x, pj.y - pi.y];
        let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
        let z = edge.measured;
        let error = [
            local[0] - z.x,
            local[1] - z.y,
            normalize_angle(pj.theta - pi.theta - z.theta),
        ];
        // ∂(R_iᵀ d)/∂θ_i = (−s d_x + c d_y, −c d_x − s d_y) = (local_y, −local_x).
        let a = [[-c, -s, local[1]], [s, -c, -local[0]], [0.0, 0.0, -1.0]];
        let b = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]];
        let [st, sr] = edge.sigma;
        let weight = [1.0 / (st * st), 1.0 / (st * st), 1.0 / (sr * sr)];
        Self {
            from: edge.from,
            to: edge.to,
            error,
            a,
            b,
            weight,
        }
    }
}

fn mat_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|r| (0..3).map(|k| m[r][k] * v[k]).sum())
}

fn mat_t_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|r| (0..3).map(|k| m[k][r] * v[k]).sum())
}

/// `Mᵀ W M` for diagonal `W`.
fn gram(m: &Mat3, w: &Vec3) -> Mat3 {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| m[k][r] * w[k] * m[k][c]).sum()))
}

/// The inverse of a symmetric positive definite 3 × 3 matrix (identity if singular).
fn invert(m: &Mat3) -> Mat3 {
    let cof = |r: usize, c: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
        m[r1][c1] * m[r2][c2] - m[r1][c2] * m[r2][c1]
    };
    let det: f64 = (0..3).map(|c| m[0][c] * cof(0, c)).sum();
    if det.abs() < 1e-300 {
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    }
    std::array::from_fn(|r| std::array::from_fn(|c| cof(c, r) / det))
}

/// The Gauss–Newton step: `H Δ = −b` by preconditioned conjugate gradients, pose 0 held.
fn solve(edges: &[Linearised], n: usize) -> Vec<Vec3> {
    let mut rhs = vec![[0.0; 3]; n];
    let mut blocks = vec![[[0.0; 3]; 3]; n];
    for e in edges {
        let we: Vec3 = std::array::from_fn(|k| -e.weight[k] * e.error[k]);
        add(&mut rhs[e.from], &mat_t_vec(&e.a, &we));
        add(&mut rhs[e.to], &mat_t_vec(&e.b, &we));
        add_mat(&mut blocks[e.from], &gram(&e.a, &e.weight));
        add_mat(&mut blocks[e.to], &gram(&e.b, &e.weight));
    }
    let preconditioner: Vec<Mat3> = blocks.iter().map(invert).collect();
    let held = |v: &mut [Vec3]| {
        if let Some(first) = v.first_mut() {
            *first = [0.0; 3];
        }
    };
    held(&mut rhs);
    let apply = |v: &[Vec3]| {
        let mut out = vec![[0.0; 3]; n];
        for e in edges {
            let jv: Vec3 =
                std::array::from_fn(|k| mat_vec(&e.a, &v[e.from])[k] + mat_vec(&e.b, &v[e.to])[k]);
            let wjv: Vec3 = std::array::from_fn(|k| e.weight[k] * jv[k]);
            add(&mut out[e.from], &mat_t_vec(&e.a, &wjv));
            add(&mut out[e.to], &mat_t_vec(&e.b, &wjv));
        }
        held(&mut out);
        out
    };
    let precondition = |r: &[Vec3]| -> Vec<Vec3> {
        let mut z: Vec<Vec3> = r
            .iter()
            .zip(&preconditioner)
            .map(|(ri, m)| mat_vec(m, ri))
            .collect();
        held(&mut z);
        z
    };
    let mut x = vec![[0.0; 3]; n];
    let mut r = rhs;
    let mut z = precondition(&r);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let target = CG_TOLERANCE * dot(&r, &r).sqrt();
    for _ in 0..CG_ITERATIONS {
        if dot(&r, &r).sqrt() <= target {
            break;
        }
        let hp = apply(&p);
        let php = dot(&p, &hp);
        if php <= 0.0 {
            break;
        }
        let alpha = rz / php;
        for i in 0..n {
            for k in 0..3 {
                x[i][k] += alpha * p[i][k];
                r[i][k] -= alpha * hp[i][k];
            }
        }
        z = precondition(&r);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..n {
            for k in 0..3 {
                p[i][k] = z[i][k] + beta * p[i][k];
            }
        }
    }
    x
}

fn add(to: &mut Vec3, v: &Vec3) {
    for k in 0..3 {
        to[k] += v[k];
    }
}

fn add_mat(to: &mut Mat3, m: &Mat3) {
    for r in 0..3 {
        for c in 0..3 {
            to[r][c] += m[r][c];
        }
    }
}

fn dot(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| u[0] * v[0] + u[1] * v[1] + u[2] * v[2])
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// The cost `Σ eᵀ Ω e` of `poses` under `edges`.
    fn cost(poses: &[Pose2], edges: &[Edge]) -> f64 {
        edges
            .iter()
            .map(|e| {
                let l = Linearised::new(e, poses);
                (0..3)
                    .map(|k| l.weight[k] * l.error[k] * l.error[k])
                    .sum::<f64>()
            })
            .sum()
    }

    /// A 4 × 4 m square walked in 1 m steps with every left turn 0.05 rad too wide, and
    /// the return to the start measured exactly.
    fn drifted_square() -> (Vec<Pose2>, Vec<Pose2>) {
        let mut truth = vec![Pose2::default()];
        let mut drifted = vec![Pose2::default()];
        for k in 1..=16 {
            let turn = if k % 4 == 0 { FRAC_PI_2 } else { 0.0 };
            let step = Pose2::new(1.0, 0.0, turn);
            let bias = if k % 4 == 0 { 0.05 } else { 0.0 };
            truth.push(truth[k - 1].compose(&step));
            drifted.push(drifted[k - 1].compose(&Pose2::new(1.0, 0.0, turn + bias)));
        }
        (truth, drifted)
    }

    #[test]
    fn a_closed_square_pulls_the_drifted_end_back_to_the_start() {
        let (truth, drifted) = drifted_square();
        let end = drifted.len() - 1;
        let off = drifted[end].translation_norm();
        assert!(off > 0.5, "the drift is {off} m");
        let mut edges = path_edges(&drifted);
        let closing = truth[0].between(&truth[end]);
        edges.push(Edge {
            from: 0,
            to: end,
            measured: closing,
            sigma: [0.01, 0.005],
        });
        let solved = optimize(&drifted, &edges);
        let gap = solved[0].between(&solved[end]);
        assert!(gap.translation_norm() < 0.02, "{gap:?}");
        assert!(
            normalize_angle(gap.theta - closing.theta).abs() < 0.01,
            "{gap:?}"
        );
        assert!(cost(&solved, &edges) < cost(&drifted, &edges) / 100.0);
        assert_eq!(solved[0], drifted[0], "the first pose is held");
    }

    #[test]
    fn consistent_measurements_leave_the_poses_where_they_are() {
        let (truth, _) = drifted_square();
        let mut edges = path_edges(&truth);
        edges.push(Edge {
            from: 2,
            to: 14,
            measured: truth[2].between(&truth[14]),
            sigma: [0.05, 0.01],
        });
        let solved = optimize(&truth, &edges);
        for (a, b) in solved.iter().zip(&truth) {
            assert!(
                (a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9,
                "{a:?} {b:?}"
            );
            assert!(normalize_angle(a.theta - b.theta).abs() < 1e-9);
        }
    }

    #[test]
    fn the_normal_equations_match_finite_differences() {
        let (_, drifted) = drifted_square();
        let mut edges = path_edges(&drifted);
        edges.push(Edge {
            from: 1,
            to: 9,
            measured: Pose2::new(0.3, -0.2, 0.5),
            sigma: [0.05, 0.01],
        });
        // The gradient of the cost, ∂/∂x of Σ eᵀΩe = 2 Σ Jᵀ Ω e, against central differences.
        let n = drifted.len();
        let mut gradient = vec![[0.0; 3]; n];
        for e in &edges {
            let l = Linearised::new(e, &drifted);
            let we: Vec3 = std::array::from_fn(|k| 2.0 * l.weight[k] * l.error[k]);
            add(&mut gradient[l.from], &mat_t_vec(&l.a, &we));
            add(&mut gradient[l.to], &mat_t_vec(&l.b, &we));
        }
        let h = 1e-6;
        for i in [1, 5, 9, 16] {
            for k in 0..3 {
                let moved = |sign: f64| {
                    let mut x = drifted.clone();
                    let mut v = [x[i].x, x[i].y, x[i].theta];
                    v[k] += sign * h;
                    x[i] = Pose2 {
                        x: v[0],
                        y: v[1],
                        theta: v[2],
                    };
                    cost(&x, &edges)
                };
                let numeric = (moved(1.0) - moved(-1.0)) / (2.0 * h);
                let scale = numeric.abs().max(1.0);
                assert!(
                    (numeric - gradient[i][k]).abs() < 1e-4 * scale,
                    "{i} {k}: {numeric} vs {}",
                    gradient[i][k]
                );
            }
        }
    }
}
