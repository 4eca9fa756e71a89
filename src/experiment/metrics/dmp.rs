//! The reference learner: a discrete dynamical movement primitive (DMP) fitted to joint angles directly
//! and rolled out open loop — what a roboticist gets by learning from the joint angles themselves,
//! against which the imitator (which sees only positions, through its own perception and body) is
//! judged. The formulation is that of the `DMP` class of the `movement_primitives` Python package
//! (Ijspeert et al. 2013, *Dynamical Movement Primitives: Learning Attractor Models for Motor
//! Behaviors*, eq. 2.1, with the forcing term not scaled by g − y₀, so that a movement that starts and
//! ends at rest is still represented):
//!
//! * transformation system, per DOF: `τ²·ÿ = α_y·(β_y·(g − y) − τ·ẏ) + f(z)`, α_y = 25, β_y = α_y/4,
//!   τ the execution time, y₀ and g the first and last demonstrated angles;
//! * canonical system, discretised at `int_dt` = 1 ms: `z(t) = b^(t/int_dt)`, `b = 1 − α_z·int_dt/τ`,
//!   with α_z chosen so that `z(τ) = 0.01`;
//! * forcing term: `f(z) = z·Σ_i w_i ψ_i(z) / Σ_i ψ_i(z)`, Gaussian `ψ_i(z) = exp(−h_i (z − c_i)²)`
//!   with centres at the phase of evenly spaced times and widths so that neighbours overlap at 0.8;
//! * fitting: target forces `f = τ²·ÿ − α_y(β_y(g − y) − τ·ẏ)` from the demonstration's finite
//!   differences (central, one-sided at the ends; final velocity and acceleration set to 0), weights
//!   by least squares (the normal equations, a vanishing ridge for stability);
//! * rollout: from y₀ at rest, fourth-order Runge–Kutta steps of the 10 ms tick.
//!
//! [`basis_count`] gives 30 basis functions per DOF or 10 per second of demonstration, whichever is
//! more.

use nalgebra::DMatrix;

pub const ALPHA_Y: f64 = 25.0;
pub const BETA_Y: f64 = ALPHA_Y / 4.0;
/// Neighbouring basis functions overlap at this value.
pub const OVERLAP: f64 = 0.8;
/// The phase at the end of the movement.
pub const GOAL_Z: f64 = 0.01;
/// The canonical system's discretisation step (s).
pub const INT_DT: f64 = 0.001;

/// α_z such that the phase falls from 1 to `goal_z` over `execution_time`.
pub fn canonical_alpha(goal_z: f64, execution_time: f64) -> f64 {
    let n_phases = (execution_time / INT_DT).round() as usize + 1;
    let steps = (n_phases.max(2) - 1) as f64;
    (1.0 - goal_z.powf(1.0 / steps)) * steps
}

/// The phase at time `t` (from the start).
pub fn phase(t: f64, alpha_z: f64, execution_time: f64) -> f64 {
    let b = (1.0 - alpha_z * INT_DT / execution_time).max(1e-10);
    b.powf(t / INT_DT)
}

/// Basis functions per DOF for a demonstration of `seconds`: 30, or 10 per second if that is more.
pub fn basis_count(seconds: f64) -> usize {
    30usize.max((10.0 * seconds).ceil() as usize)
}

/// A fitted DMP of several DOF.
#[derive(Clone, Debug, PartialEq)]
pub struct Dmp {
    pub execution_time: f64,
    pub alpha_z: f64,
    pub centers: Vec<f64>,
    pub widths: Vec<f64>,
    /// `weights[dim][basis]`.
    pub weights: Vec<Vec<f64>>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

impl Dmp {
    /// An unfitted DMP (zero weights) of `dims` DOF with `n` basis functions.
    pub fn new(dims: usize, n: usize, execution_time: f64) -> Dmp {
        let n = n.max(2);
        let alpha_z = canonical_alpha(GOAL_Z, execution_time);
        let step = execution_time / (n - 1) as f64;
        let centers: Vec<f64> = (0..n)
            .map(|i| phase(i as f64 * step, alpha_z, execution_time))
            .collect();
        let log_overlap = -OVERLAP.ln();
        let mut widths: Vec<f64> = centers
            .windows(2)
            .map(|c| log_overlap / (c[1] - c[0]).powi(2))
            .collect();
        widths.push(*widths.last().expect("two centres"));
        Dmp {
            execution_time,
            alpha_z,
            centers,
            widths,
            weights: vec![vec![0.0; n]; dims],
            start: vec![0.0; dims],
            goal: vec![0.0; dims],
        }
    }

    /// The normalised activations ψ_i(z)/Σψ at phase `z`.
    pub fn activations(&self, z: f64, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.centers
                .iter()
                .zip(&self.widths)
                .map(|(c, h)| (-h * (z - c).powi(2)).exp()),
        );
        let sum: f64 = out.iter().sum();
        if sum > 0.0 {
            out.iter_mut().for_each(|a| *a /= sum);
        }
    }

    /// Fit to `y` (rows: samples every `dt` seconds; columns: DOF).
    pub fn fit(y: &[Vec<f64>], dt: f64, n_basis: usize) -> Option<Dmp> {
        let n = y.len();
        let dims = y.first()?.len();
        if n < 3 || dims == 0 {
            return None;
        }
        let tau = (n - 1) as f64 * dt;
        let mut dmp = Dmp::new(dims, n_basis, tau);
        dmp.start = y[0].clone();
        dmp.goal = y[n - 1].clone();
        let forces: Vec<Vec<f64>> = (0..dims)
            .map(|d| {
                let q: Vec<f64> = y.iter().map(|r| r[d]).collect();
                let mut v = gradient(&q, dt);
                v[n - 1] = 0.0;
                let mut a = gradient(&v, dt);
                a[n - 1] = 0.0;
                (0..n)
                    .map(|t| {
                        tau * tau * a[t] - ALPHA_Y * (BETA_Y * (dmp.goal[d] - q[t]) - tau * v[t])
                    })
                    .collect()
            })
            .collect();
        // normal equations X·Xᵀ w = X·F with X[i][t] = z_t ψ_i(z_t)/Σψ(z_t); tiny terms skipped
        let k = dmp.centers.len();
        let mut xxt = DMatrix::<f64>::zeros(k, k);
        let mut xf = DMatrix::<f64>::zeros(k, dims);
        let mut act = Vec::new();
        for t in 0..n {
            let z = phase(t as f64 * dt, dmp.alpha_z, tau);
            dmp.activations(z, &mut act);
            let live: Vec<(usize, f64)> = act
                .iter()
                .enumerate()
                .filter(|(_, a)| **a > 1e-14)
                .map(|(i, a)| (i, z * a))
                .collect();
            for &(i, xi) in &live {
                for &(j, xj) in &live {
                    xxt[(i, j)] += xi * xj;
                }
                for (d, f) in forces.iter().enumerate() {
                    xf[(i, d)] += xi * f[t];
                }
            }
        }
        let ridge = 1e-12 * xxt.trace().max(1e-300) / k as f64;
        for i in 0..k {
            xxt[(i, i)] += ridge;
        }
        let w = match xxt.clone().cholesky() {
            Some(c) => c.solve(&xf),
            None => xxt.pseudo_inverse(1e-12).ok()? * xf,
        };
        for d in 0..dims {
            dmp.weights[d] = (0..k).map(|i| w[(i, d)]).collect();
        }
        Some(dmp)
    }

    /// The forcing term of every DOF at phase `z` (into `out`).
    fn forcing(&self, z: f64, act: &mut Vec<f64>, out: &mut [f64]) {
        self.activations(z, act);
        // only the basis functions whose activation did not underflow to exactly 0 (about 58 either
        // side of the phase at the overlap 0.8): adding their ±0 terms changed no sum, and a
        // minute-long recording's 600 basis functions per DOF made these products a sixth of its run
        let lo = act.iter().position(|&a| a != 0.0).unwrap_or(act.len());
        let hi = act.iter().rposition(|&a| a != 0.0).map_or(lo, |k| k + 1);
        for (d, w) in self.weights.iter().enumerate() {
            out[d] = z * w[lo..hi]
                .iter()
                .zip(&act[lo..hi])
                .map(|(w, a)| w * a)
                .sum::<f64>();
        }
    }

    /// Roll out open loop from the start at rest: `steps` samples `dt` apart (the first is the start).
    pub fn rollout(&self, dt: f64, steps: usize) -> Vec<Vec<f64>> {
        let dims = self.start.len();
        let tau = self.execution_time;
        let mut y = self.start.clone();
        let mut v = vec![0.0; dims];
        let mut out = Vec::with_capacity(steps);
        let mut act = Vec::new();
        let (mut f0, mut f1, mut f2) = (vec![0.0; dims], vec![0.0; dims], vec![0.0; dims]);
        let acc = |d: usize, y: f64, v: f64, f: f64| -> f64 {
            (ALPHA_Y * (BETA_Y * (self.goal[d] - y) - tau * v) + f) / (tau * tau)
        };
        for k in 0..steps {
            out.push(y.clone());
            if k + 1 == steps {
                break;
            }
            let t = k as f64 * dt;
            self.forcing(phase(t, self.alpha_z, tau), &mut act, &mut f0);
            self.forcing(phase(t + dt / 2.0, self.alpha_z, tau), &mut act, &mut f1);
            self.forcing(phase(t + dt, self.alpha_z, tau), &mut act, &mut f2);
            for d in 0..dims {
                let (y0, v0) = (y[d], v[d]);
                let k0 = acc(d, y0, v0, f0[d]);
                let c1 = v0 + dt / 2.0 * k0;
                let k1 = acc(d, y0 + dt / 2.0 * v0, c1, f1[d]);
                let c2 = v0 + dt / 2.0 * k1;
                let k2 = acc(d, y0 + dt / 2.0 * c1, c2, f1[d]);
                let c3 = v0 + dt * k2;
                let k3 = acc(d, y0 + dt * c2, c3, f2[d]);
                y[d] = y0 + dt * (v0 + dt / 6.0 * (k0 + k1 + k2));
                v[d] = v0 + dt / 6.0 * (k0 + 2.0 * k1 + 2.0 * k2 + k3);
            }
        }
        out
    }
}

/// numpy's `gradient` with unit spacing, divided by `dt`: central differences, one-sided at the ends.
fn gradient(q: &[f64], dt: f64) -> Vec<f64> {
    let n = q.len();
    (0..n)
        .map(|t| {
            if t == 0 {
                q[1] - q[0]
            } else if t == n - 1 {
                q[n - 1] - q[n - 2]
            } else {
                (q[t + 1] - q[t - 1]) / 2.0
            }
        })
        .map(|g| g / dt)
        .collect()
}

/// The reference: a DMP fitted to `fit_on` (rows every `dt` s) over `dofs`, rolled out and compared
/// with `truth` (the demonstrated angles): the RMSE in degrees over those DOF and every tick.
pub fn reference_rmse_deg(
    fit_on: &[Vec<f64>],
    truth: &[Vec<f64>],
    dofs: &[usize],
    dt: f64,
) -> Option<f64> {
    let n = fit_on.len().min(truth.len());
    if dofs.is_empty() || n < 3 {
        return None;
    }
    let columns: Vec<Vec<f64>> = fit_on[..n]
        .iter()
        .map(|r| dofs.iter().map(|&d| r[d]).collect())
        .collect();
    let dmp = Dmp::fit(&columns, dt, basis_count((n - 1) as f64 * dt))?;
    let roll = dmp.rollout(dt, n);
    let mut sq = 0.0;
    for t in 0..n {
        for (k, &d) in dofs.iter().enumerate() {
            sq += (roll[t][k] - truth[t][d]).powi(2);
        }
    }
    Some((sq / (n * dofs.len()) as f64).sqrt().to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_runs_from_one_to_the_goal_phase() {
        for tau in [0.5, 2.0, 7.3] {
            let a = canonical_alpha(GOAL_Z, tau);
            assert!((phase(0.0, a, tau) - 1.0).abs() < 1e-15);
            assert!((phase(tau, a, tau) - GOAL_Z).abs() < 1e-6, "{tau}");
        }
        let dmp = Dmp::new(1, 5, 2.0);
        assert!((dmp.centers[0] - 1.0).abs() < 1e-15);
        assert!((dmp.centers[4] - GOAL_Z).abs() < 1e-6);
        // neighbours overlap at 0.8
        for i in 0..4 {
            let h = dmp.widths[i];
            let at_next = (-h * (dmp.centers[i + 1] - dmp.centers[i]).powi(2)).exp();
            assert!((at_next - OVERLAP).abs() < 1e-12);
        }
        assert_eq!(dmp.widths[4], dmp.widths[3]);
        assert_eq!(basis_count(1.5), 30);
        assert_eq!(basis_count(4.25), 43);
    }

    #[test]
    fn without_a_forcing_term_it_is_a_critically_damped_spring() {
        // τ²ÿ = 25(6.25(g − y) − τẏ): ω = 12.5/τ, ζ = 1, so y(t) = g + (y₀ − g)(1 + ωt)e^(−ωt)
        let tau = 2.0;
        let mut dmp = Dmp::new(1, 10, tau);
        dmp.start = vec![1.0];
        dmp.goal = vec![-0.5];
        let roll = dmp.rollout(0.01, 201);
        let w = 12.5 / tau;
        for (k, y) in roll.iter().enumerate() {
            let t = k as f64 * 0.01;
            let exact = -0.5 + 1.5 * (1.0 + w * t) * (-w * t).exp();
            assert!((y[0] - exact).abs() < 1e-6, "t = {t}: {} vs {exact}", y[0]);
        }
    }

    #[test]
    fn it_reproduces_a_demonstration_that_starts_and_ends_at_rest() {
        // there and back: the goal equals the start, which a forcing term scaled by g − y₀ could not do
        let n = 301;
        let y: Vec<Vec<f64>> = (0..n)
            .map(|t| {
                let s = t as f64 / (n - 1) as f64;
                let bump = (std::f64::consts::PI * s).sin().powi(2);
                vec![0.8 * bump, -0.3 * bump + 0.1 * (6.0 * s).sin() * bump]
            })
            .collect();
        let truth = y.clone();
        let rmse = reference_rmse_deg(&y, &truth, &[0, 1], 0.01).unwrap();
        assert!(rmse < 1.0, "{rmse}°");
        // and it is a reference, not a copy: more basis functions fit better
        let cols = y.clone();
        let coarse = Dmp::fit(&cols, 0.01, 4).unwrap().rollout(0.01, n);
        let fine = Dmp::fit(&cols, 0.01, 60).unwrap().rollout(0.01, n);
        let err = |r: &[Vec<f64>]| {
            r.iter()
                .zip(&y)
                .map(|(a, b)| (a[0] - b[0]).powi(2))
                .sum::<f64>()
        };
        assert!(err(&fine) < err(&coarse) / 4.0);
        assert!(reference_rmse_deg(&y, &truth, &[], 0.01).is_none());
    }
}
