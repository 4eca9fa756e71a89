//! The spinal cord's innate primitives (Billard & Matarić 2000 §2: "The spinal circuits are built-in and
//! encode extending and retracting arm primitives, as well as rhythmic movements of legs and arms involved
//! in locomotion, i.e., central pattern generators"): the table of primitives, the joint targets each
//! discrete primitive sets (its synergy), and the walking central pattern generator. Plain data and
//! functions: the spinal cord ([`super::spinal_cord`]) runs them, PM's innate nodes are wired to them
//! (`brain::premotor`), and scenes name them.

/// The spinal primitives, in the order of their command interneurons (and of M1's trigger neurons and
/// PM's innate nodes).
pub const PRIMITIVES: [&str; 12] = [
    "walk",
    "stand",
    "reach_forward_left",
    "reach_forward_right",
    "reach_outward_left",
    "reach_outward_right",
    "retract_left",
    "retract_right",
    "grasp_left",
    "grasp_right",
    "release_left",
    "release_right",
];

/// Index of a primitive by name.
pub fn primitive_index(name: &str) -> Option<usize> {
    PRIMITIVES.iter().position(|p| *p == name)
}

/// The joint targets (DOF name, degrees) a discrete primitive sets; `walk` has none (it is rhythmic),
/// `stand` returns the walking joints to rest.
pub fn synergy(primitive: &str) -> Vec<(String, f64)> {
    let (kind, side) = match primitive.rsplit_once('_') {
        Some((k, s)) if s == "left" || s == "right" => (k, s),
        _ => (primitive, ""),
    };
    let arm = |v: &[(&str, f64)]| -> Vec<(String, f64)> {
        v.iter().map(|(j, a)| (format!("{side}_{j}"), *a)).collect()
    };
    match kind {
        "reach_forward" => arm(&[
            ("shoulder.flexion", 90.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 0.0),
            ("elbow.flexion", 0.0),
        ]),
        "reach_outward" => arm(&[
            ("shoulder.flexion", 90.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 30.0),
            ("elbow.flexion", 0.0),
        ]),
        "retract" => arm(&[
            ("shoulder.flexion", 20.0),
            ("shoulder.rotation", 0.0),
            ("shoulder.abduction", 0.0),
            ("elbow.flexion", 110.0),
        ]),
        "grasp" | "release" => {
            let closed = kind == "grasp";
            let mut v = Vec::new();
            for finger in ["index", "middle", "ring", "little"] {
                for (j, a) in [(1, 70.0), (2, 90.0), (3, 60.0)] {
                    v.push((
                        format!("{side}_{finger}_{j}.flexion"),
                        if closed { a } else { 0.0 },
                    ));
                }
            }
            v.push((
                format!("{side}_thumb_1.flexion"),
                if closed { 45.0 } else { 0.0 },
            ));
            v.push((
                format!("{side}_thumb_2.flexion"),
                if closed { 60.0 } else { 0.0 },
            ));
            v
        }
        "stand" => ["left", "right"]
            .iter()
            .flat_map(|s| {
                [
                    format!("{s}_hip.flexion"),
                    format!("{s}_knee.flexion"),
                    format!("{s}_shoulder.flexion"),
                    format!("{s}_elbow.flexion"),
                ]
            })
            .map(|d| (d, 0.0))
            .collect(),
        _ => Vec::new(),
    }
}

/// A Matsuoka half-centre oscillator: `τ_r u̇_i = −u_i − β v_i − w y_j + s`, `τ_a v̇_i = −v_i + y_i`,
/// `y_i = max(0, u_i)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HalfCentre {
    pub u: [f64; 2],
    pub v: [f64; 2],
}

const CPG_TAU_R: f64 = 0.12;
const CPG_TAU_A: f64 = 0.24;
const CPG_BETA: f64 = 2.5;
const CPG_W: f64 = 2.0;
const CPG_TONIC: f64 = 1.0;
/// Amplitude of `y_0 − y_1` in the oscillator's limit cycle (measured), used to normalise the phase.
const CPG_AMPLITUDE: f64 = 0.35;

impl HalfCentre {
    /// A started oscillator (slightly asymmetric so it leaves the symmetric fixed point).
    pub fn started() -> Self {
        Self {
            u: [0.1, 0.0],
            v: [0.0, 0.0],
        }
    }

    /// Outputs y_0, y_1.
    pub fn outputs(&self) -> [f64; 2] {
        [self.u[0].max(0.0), self.u[1].max(0.0)]
    }

    /// One Euler step of `dt` (in substeps of 1 ms for accuracy).
    pub fn step(&mut self, dt: f64) {
        let n = (dt / 0.001).round().max(1.0) as usize;
        let h = dt / n as f64;
        for _ in 0..n {
            let y = self.outputs();
            for i in 0..2 {
                let du =
                    (-self.u[i] - CPG_BETA * self.v[i] - CPG_W * y[1 - i] + CPG_TONIC) / CPG_TAU_R;
                let dv = (-self.v[i] + y[i]) / CPG_TAU_A;
                self.u[i] += h * du;
                self.v[i] += h * dv;
            }
        }
    }

    /// The walking phase signal in about [−1, 1]: positive while the left leg swings forward.
    pub fn phase(&self) -> f64 {
        let y = self.outputs();
        ((y[0] - y[1]) / CPG_AMPLITUDE).clamp(-1.5, 1.5)
    }
}

/// Offsets (DOF name, degrees) the walking CPG adds for a phase signal.
pub fn walking_offsets(phase: f64) -> [(&'static str, f64); 8] {
    [
        ("left_hip.flexion", 25.0 * phase),
        ("right_hip.flexion", -25.0 * phase),
        ("left_knee.flexion", 35.0 * phase.max(0.0)),
        ("right_knee.flexion", 35.0 * (-phase).max(0.0)),
        ("left_shoulder.flexion", -20.0 * phase),
        ("right_shoulder.flexion", 20.0 * phase),
        ("left_elbow.flexion", 15.0),
        ("right_elbow.flexion", 15.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::skeleton::Skeleton;
    use crate::schedule::TICK_SECONDS;

    #[test]
    fn the_cpg_oscillates_with_a_walking_period() {
        let mut cpg = HalfCentre::started();
        let mut phases = Vec::new();
        for _ in 0..600 {
            cpg.step(TICK_SECONDS);
            phases.push(cpg.phase());
        }
        // zero crossings upward after the transient
        let ups: Vec<usize> = (201..600)
            .filter(|&t| phases[t - 1] < 0.0 && phases[t] >= 0.0)
            .collect();
        assert!(ups.len() >= 3, "oscillates: {ups:?}");
        let period = (ups[ups.len() - 1] - ups[0]) as f64 / (ups.len() - 1) as f64 * TICK_SECONDS;
        assert!((0.6..1.6).contains(&period), "period {period} s");
        let peak = phases[200..].iter().cloned().fold(0.0, f64::max);
        assert!((0.7..1.5).contains(&peak), "normalised amplitude {peak}");
    }

    #[test]
    fn synergies_name_real_dofs() {
        let s = Skeleton::humanoid();
        for p in PRIMITIVES {
            for (dof, deg) in synergy(p) {
                let d = s.dof_index(&dof).unwrap_or_else(|| panic!("{p}: {dof}"));
                let r = deg.to_radians();
                assert!(r >= s.dofs[d].min && r <= s.dofs[d].max, "{dof} {deg}");
            }
        }
        assert_eq!(synergy("grasp_right").len(), 14);
        assert!(synergy("walk").is_empty());
    }
}
