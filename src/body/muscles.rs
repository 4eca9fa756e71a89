//! Flexor/extensor muscles and the joint integrator (pure).
//!
//! # The paper's joint equation
//! Billard & Matarić (2000) §3.1: "two muscles (flexor and extensor) for each DOF … Each muscle is
//! represented as a spring and a damper", with
//! `m·dθ/dt = (k_e·E − k_f·F)·θ + (kp_f − kp_e)·θ̇ − m·g·sin(θ)`,
//! E, F the amplitudes of the extensor and flexor motor neurons, α = 5 "a factor of conversion of muscles
//! strength resulting from the motor neuron excitation", k_e = k_f = 0.3 the spring constants,
//! kp_e = kp_f = 30 the damping constants, g = 9.81.
//!
//! That equation is first order on the left and second order on the right, does not balance
//! dimensionally, and with the paper's constants and real segment masses (SI units) cannot hold an arm
//! horizontal (which needs ≈ 10 N·m at the shoulder) nor settle within seconds.
//!
//! # The model used here: an equilibrium-point muscle pair
//! Each muscle is still a spring and a damper whose stiffness scales with its motor neuron's activation
//! through α; the flexor pulls toward `+A`, the extensor toward `−A` (A = the larger of the joint's two
//! limits in magnitude), so for one DOF with angle θ, velocity ω and inertia I:
//!
//! ```text
//! I·θ̈ = α·S·[k_f·F·(A − θ) + k_e·E·(−A − θ)] − [β·(kp_f·F + kp_e·E) + b]·θ̇ + τ_gravity
//!     = K·(θ_eq − θ) − B·θ̇ + τ_gravity
//! K    = α·S·(k_f·F + k_e·E)                      (the sum of activations sets the stiffness)
//! θ_eq = A·(k_f·F − k_e·E)/(k_f·F + k_e·E)        (their balance sets the equilibrium)
//! B    = β·(kp_f·F + kp_e·E) + b
//! ```
//!
//! Raising E and F together (same ratio) stiffens the joint without moving θ_eq; θ_eq is monotone in the
//! balance; E = F gives the rest angle 0. The paper's constants are the dimensionless factors of the model;
//! the per-DOF scales S (N·m/rad), β (N·m·s/rad) and b (passive tissue damping) come from the body
//! itself ([`DofScale::for_skeleton`]): at the paper's constants and the spinal cord's reference tone
//! (E + F = [`REFERENCE_TONE`]) the joint has stiffness `K₀ = I·ω_ref² + G/s_ref` — fast enough to settle
//! in a fraction of a second (ω_ref = 20 rad/s) and stiff enough that the heaviest load G (the subtree's
//! weight at full lever) sags it by at most s_ref = 0.03 rad — and is critically damped; the passive
//! damping is 10 % of that. Gravity acts on every segment's centre of mass in the world frame
//! (`τ_gravity = axis · Σ (c_i − o)×m_i·g` over the joint's subtree), and, as in the paper, "the internal
//! torques which keep the limbs connected are not explicitly calculated": each DOF integrates on its own
//! with its subtree's inertia at rest.
//!
//! # Integration
//! Semi-implicit: the spring and the damper are implicit, gravity explicit,
//! `ω' = (ω + h/I·(τ_g + K(θ_eq − θ))) / (1 + h·B/I + h²·K/I)`, `θ' = θ + h·ω'`, then the joint limits
//! (an inelastic stop). The linear part is unconditionally stable, so the lightest finger segment (ω_n
//! above 100 rad/s) is stable at the 1 ms substep for every parameter value in [`crate::params`]. The
//! gravity torques are evaluated at the start of each 10 ms tick and held over its ten substeps (the
//! slowest part of the dynamics; the fastest gravitational rate, a finger's, is under 30 rad/s).

use nalgebra::Vector3;

use super::kinematics::Pose;
use super::skeleton::Skeleton;

/// E + F of the spinal cord's default tone: the activation at which the per-DOF scales are calibrated.
pub const REFERENCE_TONE: f64 = 0.6;
/// Natural frequency (rad/s) of an unloaded joint at the paper's constants and the reference tone.
pub const OMEGA_REF: f64 = 20.0;
/// Largest gravitational sag (rad) of a joint at the paper's constants and the reference tone.
pub const SAG_REF: f64 = 0.03;
/// Passive (tissue) damping as a fraction of the critical damping at the reference.
pub const PASSIVE_DAMPING: f64 = 0.1;
/// The paper's constants, at which the scales are calibrated.
pub const PAPER_K: f64 = 0.3;
pub const PAPER_KP: f64 = 30.0;
pub const PAPER_ALPHA: f64 = 5.0;
pub const PAPER_G: f64 = 9.81;

/// The muscle constants (the paper's defaults) and the body-wide factors the lab exposes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MuscleParams {
    pub k_e: f64,
    pub k_f: f64,
    pub kp_e: f64,
    pub kp_f: f64,
    pub alpha: f64,
    /// Multiplies every segment's mass (gravity load and inertia; the muscles stay as they are).
    pub mass_scale: f64,
    /// g (m/s²).
    pub gravity: f64,
}

impl Default for MuscleParams {
    fn default() -> Self {
        Self {
            k_e: PAPER_K,
            k_f: PAPER_K,
            kp_e: PAPER_KP,
            kp_f: PAPER_KP,
            alpha: PAPER_ALPHA,
            mass_scale: 1.0,
            gravity: PAPER_G,
        }
    }
}

impl crate::params::Params {
    /// The muscle constants of these parameters.
    pub fn muscles(&self) -> MuscleParams {
        MuscleParams {
            k_e: self.k_e,
            k_f: self.k_f,
            kp_e: self.kp_e,
            kp_f: self.kp_f,
            alpha: self.alpha,
            mass_scale: self.mass_scale,
            gravity: self.gravity,
        }
    }
}

/// The per-DOF constants derived from the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofScale {
    /// Inertia of the DOF's subtree about its axis at rest, at mass scale 1 (kg·m²).
    pub inertia: f64,
    /// S: stiffness per unit of α·k·activation (N·m/rad).
    pub stiffness: f64,
    /// β: damping per unit of kp·activation (N·m·s/rad).
    pub damping: f64,
    /// b: passive damping (N·m·s/rad).
    pub passive_damping: f64,
    /// A: the muscles' anchor angle (rad).
    pub anchor: f64,
    /// Heaviest gravity torque at mass scale 1 and g = 9.81 (N·m).
    pub load: f64,
}

impl DofScale {
    /// Scales for every DOF of the skeleton.
    pub fn for_skeleton(skeleton: &Skeleton) -> Vec<DofScale> {
        let rest = super::kinematics::forward(
            skeleton,
            &Default::default(),
            &vec![0.0; skeleton.dof_count()],
        );
        skeleton
            .dofs
            .iter()
            .enumerate()
            .map(|(d, dof)| {
                let s = dof.segment;
                let axis = rest.dof_axis(skeleton, d);
                let origin = rest.origin[s];
                let mut inertia = 0.0;
                let mut moment = Vector3::zeros();
                for i in skeleton.subtree(s) {
                    let seg = &skeleton.segments[i];
                    let c = rest.com(skeleton, i);
                    let r = c - origin;
                    let r_perp = r - axis * r.dot(&axis);
                    let u = if seg.length > 0.0 {
                        rest.rotation[i] * seg.end / seg.length
                    } else {
                        axis
                    };
                    let along = axis.dot(&u).powi(2);
                    let own = seg.mass
                        * (seg.gyration.powi(2) * (1.0 - along) + 0.5 * seg.radius.powi(2) * along);
                    inertia += seg.mass * r_perp.norm_squared() + own;
                    moment += r * seg.mass;
                }
                let inertia = inertia.max(1e-7);
                let load = PAPER_G * moment.norm();
                let k0 = inertia * OMEGA_REF * OMEGA_REF + load / SAG_REF;
                let critical = 2.0 * (k0 * inertia).sqrt();
                DofScale {
                    inertia,
                    stiffness: k0 / (PAPER_ALPHA * PAPER_K * REFERENCE_TONE),
                    damping: critical / (PAPER_KP * REFERENCE_TONE),
                    passive_damping: PASSIVE_DAMPING * critical,
                    anchor: dof.max.abs().max(dof.min.abs()),
                    load,
                }
            })
            .collect()
    }
}

/// What a muscle pair does to its DOF this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Drive {
    /// K (N·m/rad).
    pub stiffness: f64,
    /// θ_eq (rad).
    pub equilibrium: f64,
    /// B (N·m·s/rad).
    pub damping: f64,
}

/// The spring-damper drive of one flexor/extensor pair with activations `flexor` = F and `extensor` = E
/// (each clamped to [0, 1]).
pub fn drive(scale: &DofScale, p: &MuscleParams, flexor: f64, extensor: f64) -> Drive {
    let f = flexor.clamp(0.0, 1.0);
    let e = extensor.clamp(0.0, 1.0);
    let pull = p.k_f * f + p.k_e * e;
    let (stiffness, equilibrium) = if pull > 0.0 {
        (
            p.alpha * scale.stiffness * pull,
            scale.anchor * (p.k_f * f - p.k_e * e) / pull,
        )
    } else {
        (0.0, 0.0)
    };
    Drive {
        stiffness,
        equilibrium,
        damping: scale.damping * (p.kp_f * f + p.kp_e * e) + scale.passive_damping,
    }
}

/// The activations (F, E) with total `tone` whose equilibrium is `target` (rad): the inverse of
/// [`drive`]'s θ_eq for one pair, used by the spinal cord.
pub fn activations_for(scale: &DofScale, p: &MuscleParams, target: f64, tone: f64) -> (f64, f64) {
    let r = (target / scale.anchor).clamp(-1.0, 1.0);
    let wf = p.k_e * (1.0 + r);
    let we = p.k_f * (1.0 - r);
    let f = if wf + we > 0.0 {
        tone * wf / (wf + we)
    } else {
        0.5 * tone
    };
    (f.clamp(0.0, 1.0), (tone - f).clamp(0.0, 1.0))
}

/// Gravity torque on every DOF at `pose` (N·m), with the mass scale and g of `p`.
pub fn gravity_torques(
    skeleton: &Skeleton,
    pose: &Pose,
    p: &MuscleParams,
    out: &mut Vec<f64>,
    scratch: &mut Vec<(f64, Vector3<f64>)>,
) {
    let n = skeleton.segments.len();
    scratch.clear();
    scratch.extend((0..n).map(|i| {
        (
            skeleton.segments[i].mass,
            pose.com(skeleton, i) * skeleton.segments[i].mass,
        )
    }));
    for i in (1..n).rev() {
        if let Some(parent) = skeleton.segments[i].parent {
            let (m, w) = scratch[i];
            scratch[parent].0 += m;
            scratch[parent].1 += w;
        }
    }
    let g = Vector3::new(0.0, -p.gravity * p.mass_scale, 0.0);
    out.clear();
    out.extend(skeleton.dofs.iter().enumerate().map(|(d, dof)| {
        let (m, w) = scratch[dof.segment];
        let lever = w - pose.origin[dof.segment] * m;
        pose.dof_axis(skeleton, d).dot(&lever.cross(&g))
    }));
}

/// Scratch space for [`step_body`].
#[derive(Default, Clone, Debug)]
pub struct BodyScratch {
    pub pose: Option<Pose>,
    gravity: Vec<f64>,
    subtree: Vec<(f64, Vector3<f64>)>,
    constants: Vec<Substep>,
}

/// `substeps` substeps of `h` of the whole body: gravity at the current pose (held for the substeps:
/// it changes little in one 10 ms tick, and the stiff parts — springs and dampers — stay implicit in
/// every substep), then every DOF integrated.
/// `known`: the pose at `angles` when the caller already has it (it must be
/// `forward(skeleton, placement, angles)`); `None`: computed here.
#[allow(clippy::too_many_arguments)]
pub fn step_body(
    skeleton: &Skeleton,
    scales: &[DofScale],
    p: &MuscleParams,
    placement: &super::kinematics::Placement,
    drives: &[Drive],
    angles: &mut [f64],
    velocities: &mut [f64],
    h: f64,
    substeps: u32,
    scratch: &mut BodyScratch,
    known: Option<&Pose>,
) {
    let pose = match known {
        Some(pose) => pose,
        None => {
            let pose = scratch
                .pose
                .get_or_insert_with(|| super::kinematics::forward(skeleton, placement, angles));
            super::kinematics::forward_into(skeleton, placement, angles, pose);
            pose
        }
    };
    gravity_torques(
        skeleton,
        pose,
        p,
        &mut scratch.gravity,
        &mut scratch.subtree,
    );
    // every DOF advances one substep before any takes the next ([`Substep`], the tick's constants
    // hoisted): 65 independent chains to pipeline, not one
    let n = skeleton.dofs.len();
    let c = &mut scratch.constants;
    c.clear();
    c.extend(skeleton.dofs.iter().enumerate().map(|(d, dof)| {
        let inertia = scales[d].inertia * p.mass_scale;
        let (k, b) = (drives[d].stiffness, drives[d].damping);
        Substep {
            rate: h / inertia,
            divisor: 1.0 + h * b / inertia + h * h * k / inertia,
            stiffness: k,
            equilibrium: drives[d].equilibrium,
            gravity: scratch.gravity[d],
            min: dof.min,
            max: dof.max,
        }
    }));
    let (angles, velocities) = (&mut angles[..n], &mut velocities[..n]);
    for _ in 0..substeps {
        for ((q, w), c) in angles.iter_mut().zip(velocities.iter_mut()).zip(c.iter()) {
            (*q, *w) = c.step(*q, *w, h);
        }
    }
}

/// One DOF's semi-implicit step, with the tick's constants computed once: ω' from the spring and
/// damper implicit, θ' = θ + h·ω', stopped at the joint's limits.
#[derive(Clone, Copy, Debug)]
struct Substep {
    rate: f64,
    divisor: f64,
    stiffness: f64,
    equilibrium: f64,
    gravity: f64,
    min: f64,
    max: f64,
}

impl Substep {
    #[inline(always)]
    fn step(&self, theta: f64, omega: f64, h: f64) -> (f64, f64) {
        let mut w = (omega
            + self.rate * (self.gravity + self.stiffness * (self.equilibrium - theta)))
            / self.divisor;
        let mut q = theta + h * w;
        if q > self.max {
            q = self.max;
            w = w.min(0.0);
        } else if q < self.min {
            q = self.min;
            w = w.max(0.0);
        }
        (q, w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::kinematics::{Placement, forward};
    use proptest::prelude::*;

    fn setup() -> (Skeleton, Vec<DofScale>) {
        let s = Skeleton::humanoid();
        let scales = DofScale::for_skeleton(&s);
        (s, scales)
    }

    #[test]
    fn shoulder_load_is_about_ten_newton_metres() {
        let (s, scales) = setup();
        let d = s.dof_index("left_shoulder.flexion").unwrap();
        assert!(
            (9.0..12.0).contains(&scales[d].load),
            "load {}",
            scales[d].load
        );
        // horizontal arm: gravity torque at 90° flexion ≈ −load (pulls the arm down: negative flexion)
        let mut q = vec![0.0; 65];
        q[d] = std::f64::consts::FRAC_PI_2;
        let pose = forward(&s, &Placement::default(), &q);
        let mut g = Vec::new();
        gravity_torques(&s, &pose, &MuscleParams::default(), &mut g, &mut Vec::new());
        assert!(
            (g[d] + scales[d].load).abs() < 1e-3 * scales[d].load,
            "{} vs {}",
            g[d],
            scales[d].load
        );
        // at rest the hanging arm feels almost no torque (only the thumb sits in front of the line)
        let pose = forward(&s, &Placement::default(), &vec![0.0; 65]);
        gravity_torques(&s, &pose, &MuscleParams::default(), &mut g, &mut Vec::new());
        assert!(g[d].abs() < 0.01 * scales[d].load, "rest torque {}", g[d]);
    }

    #[test]
    fn balance_sets_equilibrium_and_sum_sets_stiffness() {
        let (s, scales) = setup();
        let p = MuscleParams::default();
        let d = s.dof_index("right_elbow.flexion").unwrap();
        let a = drive(&scales[d], &p, 0.3, 0.3);
        assert_eq!(a.equilibrium, 0.0);
        let b = drive(&scales[d], &p, 0.4, 0.2);
        let c = drive(&scales[d], &p, 0.8, 0.4);
        assert!((b.equilibrium - c.equilibrium).abs() < 1e-12);
        assert!((c.stiffness - 2.0 * b.stiffness).abs() < 1e-9);
        assert!(b.equilibrium > 0.0);
        // inverse
        for target in [-0.5, 0.0, 0.3, 1.2, 2.0] {
            let (f, e) = activations_for(&scales[d], &p, target, 0.6);
            assert!((f + e - 0.6).abs() < 1e-12);
            let t = drive(&scales[d], &p, f, e).equilibrium;
            assert!(
                (t - target.clamp(-scales[d].anchor, scales[d].anchor)).abs() < 1e-12,
                "{t} vs {target}"
            );
        }
        // with unequal spring constants the inverse still hits the target
        let q = MuscleParams {
            k_e: 0.5,
            k_f: 0.2,
            ..p
        };
        let (f, e) = activations_for(&scales[d], &q, 0.7, 0.6);
        assert!((drive(&scales[d], &q, f, e).equilibrium - 0.7).abs() < 1e-12);
    }

    #[test]
    fn the_reference_joint_is_critically_damped() {
        let (_, scales) = setup();
        let p = MuscleParams::default();
        for sc in &scales {
            let dr = drive(sc, &p, 0.3, 0.3);
            let zeta =
                (dr.damping - sc.passive_damping) / (2.0 * (dr.stiffness * sc.inertia).sqrt());
            assert!((zeta - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn a_known_pose_steps_the_body_exactly_as_computing_it() {
        let (s, scales) = setup();
        let p = MuscleParams::default();
        let drives: Vec<Drive> = (0..65)
            .map(|d| drive(&scales[d], &p, 0.1 + 0.01 * d as f64, 0.3))
            .collect();
        let placement = Placement::at_x(0.7);
        let start: Vec<f64> = (0..65).map(|d| 0.3 * s.dofs[d].max).collect();
        let (mut q1, mut w1) = (start.clone(), vec![0.0; 65]);
        let (mut q2, mut w2) = (start, vec![0.0; 65]);
        let (mut a, mut b) = (BodyScratch::default(), BodyScratch::default());
        // one tick of the body, given its pose or computing it
        let step =
            |q: &mut Vec<f64>, w: &mut Vec<f64>, sc: &mut BodyScratch, known: Option<&Pose>| {
                step_body(
                    &s, &scales, &p, &placement, &drives, q, w, 0.001, 10, sc, known,
                )
            };
        for _ in 0..50 {
            step(&mut q1, &mut w1, &mut a, None);
            let known = forward(&s, &placement, &q2);
            step(&mut q2, &mut w2, &mut b, Some(&known));
        }
        assert!(q1.iter().zip(&q2).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(w1.iter().zip(&w2).all(|(x, y)| x.to_bits() == y.to_bits()));
        // and the pose matters: a wrong one steps differently (gravity acts at the pose given)
        let wrong = forward(&s, &placement, &vec![0.0; 65]);
        let (mut q3, mut w3) = (q1.clone(), w1.clone());
        step(&mut q1, &mut w1, &mut a, None);
        step(&mut q3, &mut w3, &mut b, Some(&wrong));
        assert!(q1 != q3);
    }

    proptest! {
        #[test]
        fn integration_stays_finite_and_inside_limits(
            k_e in 0.01f64..3.0, k_f in 0.01f64..3.0, kp_e in 0.0f64..300.0, kp_f in 0.0f64..300.0,
            alpha in 0.1f64..50.0, mass_scale in 0.1f64..3.0, gravity in 0.0f64..30.0,
            act in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 65),
            start in prop::collection::vec(-1.0f64..1.0, 65),
        ) {
            let (s, scales) = setup();
            let p = MuscleParams { k_e, k_f, kp_e, kp_f, alpha, mass_scale, gravity };
            let drives: Vec<Drive> = (0..65).map(|d| drive(&scales[d], &p, act[d].0, act[d].1)).collect();
            let mut q: Vec<f64> = (0..65).map(|d| {
                let dof = &s.dofs[d];
                if start[d] >= 0.0 { start[d] * dof.max } else { -start[d] * dof.min }
            }).collect();
            let mut w = vec![0.0; 65];
            let mut scratch = BodyScratch::default();
            for _ in 0..200 {
                step_body(&s, &scales, &p, &Placement::default(), &drives, &mut q, &mut w, 0.001, 10, &mut scratch, None);
            }
            for d in 0..65 {
                let dof = &s.dofs[d];
                prop_assert!(q[d].is_finite() && w[d].is_finite());
                prop_assert!(q[d] >= dof.min - 1e-12 && q[d] <= dof.max + 1e-12);
                prop_assert!(w[d].abs() < 1e4, "{} ω = {}", dof.name, w[d]);
            }
        }
    }
}
