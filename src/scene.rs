//! Scenes: RON files in `scenes/` that say what the imitatee demonstrates, with which parameters,
//! noise and seed, and the plan of phases (observe N repetitions, rest, reproduce).
//!
//! ```ron
//! (
//!     format_version: 1,
//!     name: "Sequence 1",
//!     seed: 1,
//!     parameters: { "observation_noise": 0.0 },   // any parameter of `mimesis run --set`; the rest default
//!     demonstration: Program((
//!         repetition_seconds: 5.5,
//!         steps: [
//!             (at: 0.5, label: "arms out", targets: { "left_shoulder.abduction": 80.0 }),
//!             (at: 1.5, primitives: ["grasp_right"]),
//!         ],
//!     )),
//!     phases: [Observe(repetitions: 3), Rest(seconds: 1.0), Reproduce(cycles: 1)],
//! )
//! ```
//!
//! A scene may teach several named **skills**: `demonstrations: { "wave": Program((…)), "reach":
//! Recording((…)) }` instead of `demonstration` (which means one skill named `"main"`), with phases that
//! name them: `Observe(repetitions: 3, skill: "wave")`, `Reproduce(cycles: 1, skill: "wave")`,
//! `Recognize(skill: "wave", steps: 2, complete: true)`. A phase naming no skill plays the first.
//!
//! A program step sets joint targets in degrees (DOF names as `mimesis skeleton` prints them) and may
//! trigger spinal primitives; targets accumulate within a repetition (each repetition starts again from
//! the rest posture) and are held by the imitatee's spinal cord until changed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::body::primitives::{PRIMITIVES, primitive_index, synergy};
use crate::body::skeleton::Skeleton;
pub use crate::demonstration::RecordingSpec;
use crate::demonstration::{MotorProgram, ProgramStep};
use crate::params::Params;
use crate::plan::PhaseStep;

/// The scene format this build writes and reads.
pub const SCENE_FORMAT_VERSION: u32 = 1;
/// The longest plan a scene may ask for (simulated seconds: 24 h). An hour-long run is honest; ten
/// thousand hour-long cycles are a typo, refused before anything is allocated for them.
pub const MAX_PLAN_SECONDS: f64 = 86_400.0;

/// A scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub format_version: u32,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub seed: u64,
    /// Parameter overrides by name.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// The one demonstration of a single-skill scene (the skill `"main"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstration: Option<DemonstrationSpec>,
    /// Named demonstrations: the skills of a repertoire, in the order written.
    #[serde(default, skip_serializing_if = "Skills::is_empty")]
    pub demonstrations: Skills,
    pub phases: Vec<PhaseStep>,
}

/// A scene's named demonstrations in the order written; two with one name are refused when read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skills(pub Vec<(String, DemonstrationSpec)>);

impl Skills {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl Serialize for Skills {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Skills {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Skills;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of skill names to demonstrations")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Skills, A::Error> {
                let mut out: Vec<(String, DemonstrationSpec)> = Vec::new();
                while let Some((name, spec)) = map.next_entry::<String, DemonstrationSpec>()? {
                    if out.iter().any(|(n, _)| *n == name) {
                        return Err(serde::de::Error::custom(format!(
                            "two skills are named `{name}`"
                        )));
                    }
                    out.push((name, spec));
                }
                Ok(Skills(out))
            }
        }
        d.deserialize_map(Visitor)
    }
}

pub use crate::plan::MAX_SKILL_NAME;
/// The most skills a scene teaches.
pub const MAX_SKILLS: usize = 256;

/// What the imitatee does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum DemonstrationSpec {
    /// A timed motor program driving the imitatee's own spinal cord and motor neurons.
    Program(ProgramSpec),
    /// A motion recording played on the imitatee's joints.
    Recording(RecordingSpec),
}

/// A scripted motor program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgramSpec {
    /// Length of one repetition (s); default: the last step's time + 1 s.
    #[serde(default)]
    pub repetition_seconds: Option<f64>,
    pub steps: Vec<StepSpec>,
}

/// One step of a motor program.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// Onset (s from the start of the repetition).
    pub at: f64,
    #[serde(default)]
    pub label: String,
    /// Joint targets: DOF name → degrees.
    #[serde(default)]
    pub targets: BTreeMap<String, f64>,
    /// Spinal primitives to trigger.
    #[serde(default)]
    pub primitives: Vec<String>,
}

/// A scene problem, located.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}{location}: {message}")]
pub struct SceneError {
    pub file: String,
    /// `:line:column` when known, else empty or a description of the place.
    pub location: String,
    pub message: String,
}

impl Scene {
    /// Parse and validate a scene from text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Scene, SceneError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let scene: Scene = options.from_str(text).map_err(|e| SceneError {
            file: file.to_string(),
            location: format!(":{}:{}", e.span.start.line, e.span.start.col),
            message: e.code.to_string(),
        })?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// Read a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(|e| SceneError {
            file: file.clone(),
            location: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        if meta.len() > 64 * 1024 * 1024 {
            return Err(SceneError {
                file,
                location: String::new(),
                message: "larger than 64 MiB; not a scene".into(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: file.clone(),
            location: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Scene::parse(&file, &text)
    }

    fn err(file: &str, location: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError {
            file: file.to_string(),
            location: location.into(),
            message: message.into(),
        }
    }

    /// Check everything a run needs.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        if self.format_version > SCENE_FORMAT_VERSION {
            return Err(Self::err(
                file,
                "",
                format!(
                    "format_version {} is newer than this build understands ({SCENE_FORMAT_VERSION}); update mimesis",
                    self.format_version
                ),
            ));
        }
        if self.format_version == 0 {
            return Err(Self::err(
                file,
                "",
                "format_version 0 is not a scene version (the first is 1)",
            ));
        }
        self.params(file)?;
        match (&self.demonstration, self.demonstrations.is_empty()) {
            (None, true) => {
                return Err(Self::err(
                    file,
                    "",
                    "no demonstration: give `demonstration` or `demonstrations`",
                ));
            }
            (Some(_), false) => {
                return Err(Self::err(
                    file,
                    " (demonstrations)",
                    "give either `demonstration` (one skill) or `demonstrations` (named skills), not both",
                ));
            }
            _ => {}
        }
        if self.demonstrations.0.len() > MAX_SKILLS {
            return Err(Self::err(
                file,
                " (demonstrations)",
                format!("at most {MAX_SKILLS} skills"),
            ));
        }
        for (name, _) in &self.demonstrations.0 {
            if name.trim().is_empty() || name.chars().count() > MAX_SKILL_NAME {
                return Err(Self::err(
                    file,
                    format!(" (demonstrations.`{name}`)"),
                    format!("a skill's name has 1 to {MAX_SKILL_NAME} characters"),
                ));
            }
        }
        if self.phases.is_empty() {
            return Err(Self::err(file, " (phases)", "the plan has no phase"));
        }
        let names = self.skill_names();
        for (k, p) in self.phases.iter().enumerate() {
            let bad = match *p {
                PhaseStep::Observe { repetitions, .. } => (repetitions == 0
                    || repetitions > 10_000)
                    .then(|| "repetitions must be 1 to 10000".to_string()),
                PhaseStep::Rest { seconds } => (!(0.0..=3600.0).contains(&seconds))
                    .then(|| "rest seconds must be in [0, 3600]".to_string()),
                PhaseStep::Reproduce { cycles, .. } => (cycles == 0 || cycles > 10_000)
                    .then(|| "cycles must be 1 to 10000".to_string()),
                PhaseStep::Recognize { steps, .. } => {
                    (steps == 0).then(|| "a cue shows at least 1 step".to_string())
                }
            };
            let bad = bad.or_else(|| {
                p.skill()
                    .filter(|n| !names.iter().any(|m| m == n))
                    .map(|n| format!("no skill is named `{n}`; the scene's: {}", names.join(", ")))
            });
            if let Some(msg) = bad {
                return Err(Self::err(file, format!(" (phases[{k}])"), msg));
            }
        }
        let skills = self.demonstrations_compiled(file, &Skeleton::humanoid())?;
        let drive = crate::plan::Drive::with_skills(
            skills
                .iter()
                .map(|(name, d)| crate::plan::SkillPlan {
                    name: name.clone(),
                    repetition_ticks: crate::plan::repetition_ticks(d.repetition_seconds),
                    onsets: vec![],
                })
                .collect(),
            self.phases.clone(),
        );
        let total = drive.plan_ticks() as f64 * crate::schedule::TICK_SECONDS;
        if total > MAX_PLAN_SECONDS {
            return Err(Self::err(
                file,
                " (phases)",
                format!(
                    "the plan lasts {total:.0} s ({:.0} h of {:.1} s repetitions); a run lasts at most {MAX_PLAN_SECONDS} s (24 h)",
                    total / 3600.0,
                    skills[0].1.repetition_seconds
                ),
            ));
        }
        Ok(())
    }

    /// The skills' names, in order (`"main"` for a single demonstration).
    pub fn skill_names(&self) -> Vec<String> {
        self.skill_specs().into_iter().map(|(n, _)| n).collect()
    }

    /// The skills and their demonstrations, in order.
    pub fn skill_specs(&self) -> Vec<(String, &DemonstrationSpec)> {
        match &self.demonstration {
            Some(d) => vec![(crate::plan::MAIN_SKILL.to_string(), d)],
            None => self
                .demonstrations
                .0
                .iter()
                .map(|(n, d)| (n.clone(), d))
                .collect(),
        }
    }

    /// Every skill's demonstration, compiled.
    pub fn demonstrations_compiled(
        &self,
        file: &str,
        skeleton: &Skeleton,
    ) -> Result<Vec<(String, crate::demonstration::Demonstration)>, SceneError> {
        let single = self.demonstration.is_some();
        self.skill_specs()
            .into_iter()
            .map(|(name, spec)| {
                let place = if single {
                    " (demonstration".to_string()
                } else {
                    format!(" (demonstrations.`{name}`")
                };
                compile(spec, file, &place, skeleton).map(|d| (name, d))
            })
            .collect()
    }

    /// The parameters: defaults overridden by the scene.
    pub fn params(&self, file: &str) -> Result<Params, SceneError> {
        let mut p = Params::default();
        for (name, &value) in &self.parameters {
            p.set(name, value)
                .map_err(|e| Self::err(file, format!(" (parameters.{name})"), e.to_string()))?;
        }
        Ok(p)
    }

    /// Compile the first skill's demonstration: a motor program, or a recording read, mapped and
    /// retargeted.
    pub fn demonstration(
        &self,
        file: &str,
        skeleton: &Skeleton,
    ) -> Result<crate::demonstration::Demonstration, SceneError> {
        let mut all = self.demonstrations_compiled(file, skeleton)?;
        if all.is_empty() {
            return Err(Self::err(file, "", "no demonstration"));
        }
        Ok(all.swap_remove(0).1)
    }

    /// Compile the first skill's program against a skeleton.
    pub fn program(&self, file: &str, skeleton: &Skeleton) -> Result<MotorProgram, SceneError> {
        match self.skill_specs().first() {
            Some((_, DemonstrationSpec::Program(spec))) => {
                program(spec, file, " (demonstration", skeleton)
            }
            _ => Err(Self::err(file, " (demonstration)", "not a motor program")),
        }
    }
}

/// Compile one demonstration; `place` opens the location in errors (` (demonstration`).
fn compile(
    spec: &DemonstrationSpec,
    file: &str,
    place: &str,
    skeleton: &Skeleton,
) -> Result<crate::demonstration::Demonstration, SceneError> {
    match spec {
        DemonstrationSpec::Program(p) => Ok(crate::demonstration::Demonstration::program(program(
            p, file, place, skeleton,
        )?)),
        DemonstrationSpec::Recording(spec) => {
            let bad = |m: String| Scene::err(file, format!("{place})"), m);
            if let Some(problem) = recording_spec_problem(spec) {
                return Err(bad(problem));
            }
            let path = resolve_relative(&spec.path, file);
            crate::demonstration::cache::compiled(&path, spec, skeleton, || {
                let recording = crate::demonstration::recording::load(&path, spec.fps)
                    .map_err(|e| bad(e.to_string()))?;
                recorded_demonstration(&recording, spec, skeleton).map_err(bad)
            })
        }
    }
}

/// Compile a motor program against a skeleton; `place` opens the location in errors.
fn program(
    spec: &ProgramSpec,
    file: &str,
    place: &str,
    skeleton: &Skeleton,
) -> Result<MotorProgram, SceneError> {
    {
        if spec.steps.is_empty() {
            return Err(Scene::err(
                file,
                format!("{place})"),
                "the program has no step",
            ));
        }
        let mut posture = vec![0.0; skeleton.dof_count()];
        let mut steps = Vec::new();
        let mut last_at = f64::NEG_INFINITY;
        for (k, step) in spec.steps.iter().enumerate() {
            let place = format!(
                "{place} step {k}{})",
                if step.label.is_empty() {
                    String::new()
                } else {
                    format!(", `{}`", step.label)
                }
            );
            if !step.at.is_finite() || step.at < 0.0 || step.at > 3600.0 {
                return Err(Scene::err(
                    file,
                    place,
                    format!("at = {} must be in [0, 3600] s", step.at),
                ));
            }
            if step.at <= last_at {
                return Err(Scene::err(
                    file,
                    place,
                    format!(
                        "at = {} is not after the previous step ({last_at})",
                        step.at
                    ),
                ));
            }
            last_at = step.at;
            let before = posture.clone();
            let mut prims = Vec::new();
            for name in &step.primitives {
                let index = primitive_index(name).ok_or_else(|| {
                    Scene::err(
                        file,
                        place.clone(),
                        format!(
                            "unknown primitive `{name}`; valid: {}",
                            PRIMITIVES.join(", ")
                        ),
                    )
                })?;
                for (dof, deg) in synergy(name) {
                    let d = skeleton.dof_index(&dof).expect("synergies name real DOF");
                    posture[d] = deg.to_radians();
                }
                prims.push(index);
            }
            for (name, &deg) in &step.targets {
                let d = skeleton.dof_index(name).ok_or_else(|| {
                    Scene::err(
                        file,
                        place.clone(),
                        format!("unknown DOF `{name}` (see `mimesis skeleton` for the names)"),
                    )
                })?;
                let dof = &skeleton.dofs[d];
                let r = deg.to_radians();
                if !deg.is_finite() || r < dof.min - 1e-9 || r > dof.max + 1e-9 {
                    return Err(Scene::err(
                        file,
                        place.clone(),
                        format!(
                            "{name} = {deg}° is outside its range [{:.0}, {:.0}]°",
                            dof.min.to_degrees(),
                            dof.max.to_degrees()
                        ),
                    ));
                }
                posture[d] = r;
            }
            let moves = (0..posture.len())
                .filter(|&d| (posture[d] - before[d]).abs() > 1e-12)
                .collect();
            steps.push(ProgramStep {
                at: step.at,
                label: step.label.clone(),
                posture: posture.clone(),
                primitives: prims,
                moves,
            });
        }
        let repetition_seconds = spec.repetition_seconds.unwrap_or(last_at + 1.0);
        if !repetition_seconds.is_finite()
            || repetition_seconds <= last_at
            || repetition_seconds > 3600.0
        {
            return Err(Scene::err(
                file,
                format!("{place}.repetition_seconds)"),
                format!(
                    "{repetition_seconds} s must be longer than the last step's time ({last_at} s)"
                ),
            ));
        }
        Ok(MotorProgram {
            repetition_seconds,
            steps,
        })
    }
}

/// What is wrong with how a scene plays a recording (its ranges), if anything.
pub fn recording_spec_problem(spec: &crate::demonstration::RecordingSpec) -> Option<String> {
    if !(spec.speed.is_finite() && spec.speed > 0.01 && spec.speed <= 100.0) {
        return Some(format!("speed {} must be in (0.01, 100]", spec.speed));
    }
    if spec.repeat == 0 || spec.repeat > 1000 {
        return Some(format!("repeat {} must be 1 to 1000", spec.repeat));
    }
    if !(spec.transition.is_finite() && (0.0..=10.0).contains(&spec.transition)) {
        return Some(format!(
            "transition {} must be in [0, 10] s",
            spec.transition
        ));
    }
    if !spec.start.is_finite()
        || spec.start < 0.0
        || spec.end.is_some_and(|e| !e.is_finite() || e <= spec.start)
    {
        return Some("start must be ≥ 0 and end after start".into());
    }
    None
}

/// A read recording played as `spec` says (whose ranges [`recording_spec_problem`] passed), bounded
/// before its ticks are allocated: mapped, retargeted and resampled to the scene's demonstration.
pub fn recorded_demonstration(
    recording: &crate::demonstration::recording::Recording,
    spec: &crate::demonstration::RecordingSpec,
    skeleton: &Skeleton,
) -> Result<crate::demonstration::Demonstration, String> {
    let clip = recording.duration();
    // a loop plays whole loops from anywhere in it; else the part from start to end
    let part = if spec.wrap {
        clip
    } else {
        (spec.end.unwrap_or(clip).min(clip) - spec.start.min(clip)).max(0.0)
    };
    let played = part / spec.speed * spec.repeat as f64;
    if played > MAX_PLAN_SECONDS {
        return Err(format!(
            "a repetition plays {played:.0} s (speed {}, repeat {}); a run lasts at most {MAX_PLAN_SECONDS} s",
            spec.speed, spec.repeat
        ));
    }
    crate::demonstration::Demonstration::recording(recording, spec, skeleton)
}

/// A scene as RON text, as scene files are written (`import --scene-out`, a lesson saved from the lab).
pub fn to_text(scene: &Scene) -> Result<String, String> {
    ron::ser::to_string_pretty(
        scene,
        ron::ser::PrettyConfig::default()
            .struct_names(false)
            .extensions(ron::extensions::Extensions::IMPLICIT_SOME),
    )
    .map_err(|e| e.to_string())
}

/// A path from a scene: as given (from the working folder), else from the scene file's folder, else from
/// its parent (a scene in `scenes/` naming `assets/…`).
pub fn resolve_relative(path: &str, scene_file: &str) -> PathBuf {
    let p = PathBuf::from(path);
    if p.is_absolute() || p.exists() {
        return p;
    }
    let dir = Path::new(scene_file).parent().unwrap_or(Path::new("."));
    for base in [dir.to_path_buf(), dir.join("..")] {
        let candidate = base.join(path);
        if candidate.exists() {
            return candidate;
        }
    }
    p
}

/// Resolve a scene argument: a path, or a name in `scenes/` (with or without `.ron`).
pub fn resolve(arg: &str) -> PathBuf {
    let p = PathBuf::from(arg);
    if p.exists() {
        return p;
    }
    let in_scenes = Path::new("scenes").join(arg);
    if in_scenes.exists() {
        return in_scenes;
    }
    let with_ext = Path::new("scenes").join(format!("{arg}.ron"));
    if with_ext.exists() {
        return with_ext;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn valid() -> String {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/sequence1.ron"))
            .unwrap()
    }

    #[test]
    fn the_shipped_scene_parses() {
        let s = Scene::parse("s.ron", &valid()).unwrap();
        assert_eq!(s.phases.len(), 3);
        let p = s.program("s.ron", &Skeleton::humanoid()).unwrap();
        assert_eq!(p.steps.len(), 5);
        assert_eq!(p.repetition_seconds, 6.0);
    }

    #[test]
    fn versions_and_parameters_are_checked() {
        let e = Scene::parse(
            "s.ron",
            &valid().replace("format_version: 1", "format_version: 2"),
        )
        .unwrap_err();
        assert!(e.message.contains("newer"), "{e}");
        let e = Scene::parse(
            "s.ron",
            &valid().replace("parameters: {}", "parameters: {\"theta\": 0.2}"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("parameters.theta") && e.message.contains("[1, 10]"),
            "{e}"
        );
        let e = Scene::parse(
            "s.ron",
            &valid().replace(
                "\"left_elbow.flexion\": 90.0",
                "\"left_elbow.flexion\": 190.0",
            ),
        )
        .unwrap_err();
        assert!(e.message.contains("outside its range"), "{e}");
        let e = Scene::parse("s.ron", &valid().replace("at: 1.5,", "at: 0.2,")).unwrap_err();
        assert!(e.message.contains("not after the previous step"), "{e}");
    }

    #[test]
    fn skills_are_named_once_and_phases_name_real_ones() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/repertoire.ron"
        ))
        .unwrap();
        let s = Scene::parse("r.ron", &text).unwrap();
        assert_eq!(s.skill_names(), ["sequence1", "sequence3", "five_steps"]);
        let e = Scene::parse(
            "r.ron",
            &text.replace("\"five_steps\": Program", "\"sequence1\": Program"),
        )
        .unwrap_err();
        assert!(
            e.message.contains("two skills are named `sequence1`") && e.location.starts_with(':'),
            "{e}"
        );
        let e = Scene::parse(
            "r.ron",
            &text.replace("skill: \"sequence3\")", "skill: \"nope\")"),
        )
        .unwrap_err();
        assert!(
            e.message.contains("no skill is named `nope`") && e.location.contains("phases["),
            "{e}"
        );
        // a single demonstration is the skill `main`
        assert_eq!(
            Scene::parse("s.ron", &valid()).unwrap().skill_names(),
            ["main"]
        );
    }

    #[test]
    fn the_whole_path_fuzz_starts_from_recordings_that_play() {
        use crate::demonstration::recording::{self, fuzz};
        for (name, text) in fuzz::sources() {
            let spec: crate::demonstration::RecordingSpec =
                ron::from_str(&format!("(path: \"{name}\")")).unwrap();
            let r = if name.ends_with(".json") {
                let frames = vec![(name.to_string(), text); 25];
                crate::demonstration::keypoints::parse_openpose_frames(name, &frames, 25.0)
            } else {
                recording::parse(std::path::Path::new(name), name, text, None)
            }
            .unwrap();
            let d = recorded_demonstration(&r, &spec, &Skeleton::humanoid()).unwrap();
            assert!(
                d.playback.is_some_and(|p| p.mapped.iter().any(|&m| m)),
                "{name}"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
            let text = String::from_utf8_lossy(&bytes);
            let e = Scene::parse("g.ron", &text).unwrap_err();
            prop_assert!(e.to_string().starts_with("g.ron"), "{}", e);
        }

        #[test]
        fn truncations_name_a_position(cut in 0usize..3000) {
            let text = valid();
            let body_end = text.rfind(')').unwrap();
            let cut = cut.min(body_end);
            if let Some(prefix) = text.get(..cut) {
                let e = Scene::parse("t.ron", prefix).unwrap_err();
                prop_assert!(e.to_string().starts_with("t.ron:"), "{}", e);
            }
        }

        /// From bytes to the scene's demonstration: each loader, the bounds, mapping, retargeting,
        /// resampling and the moves from and to rest, under any way of playing it the scene allows.
        #[test]
        fn recordings_never_panic_on_their_whole_path(
            which in 0usize..5,
            edits in prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 0..6),
            speed in prop_oneof![Just(1.0), 0.011f64..100.0],
            repeat in prop_oneof![Just(1u32), 1u32..1000],
            start in prop_oneof![Just(0.0), 0.0f64..100.0],
            end in prop::option::of(0.0f64..1e6),
            wrap in any::<bool>(),
            transition in 0.0f64..10.0,
        ) {
            use crate::demonstration::recording::{self, fuzz};
            let (name, text) = fuzz::sources()[which].clone();
            let text = String::from_utf8_lossy(&fuzz::mutate(text.into_bytes(), &edits)).to_string();
            let spec = crate::demonstration::RecordingSpec {
                path: name.into(),
                start,
                end: end.map(|e| start + e),
                speed,
                repeat,
                wrap,
                fps: None,
                plane: Default::default(),
                retarget: Default::default(),
                transition,
                avatar: Default::default(),
            };
            prop_assert!(recording_spec_problem(&spec).is_none());
            let parsed = if name.ends_with(".json") {
                // an OpenPose folder: the frame as a second of frames
                let frames = vec![(name.to_string(), text); 25];
                crate::demonstration::keypoints::parse_openpose_frames(name, &frames, 25.0)
                    .and_then(|r| recording::check_span(name, r))
            } else {
                recording::parse(std::path::Path::new(name), name, text, None)
            };
            match parsed {
                Ok(r) => {
                    if let Ok(d) = recorded_demonstration(&r, &spec, &Skeleton::humanoid()) {
                        let p = d.playback.expect("a recording plays");
                        prop_assert!(p.ticks.len() as f64 * crate::schedule::TICK_SECONDS <= MAX_PLAN_SECONDS + 30.0);
                        prop_assert!(p.ticks.iter().flatten().all(|a| a.is_finite()));
                    }
                }
                Err(e) => prop_assert!(e.to_string().starts_with(name), "{}", e),
            }
        }

        /// A repertoire's skills and named phases: any byte changed, never a panic, always located.
        #[test]
        fn repertoire_mutations_never_panic(pos in 0usize..20000, byte in any::<u8>(), delete in any::<bool>()) {
            let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/repertoire.ron")).unwrap();
            let mut bytes = text.into_bytes();
            let pos = pos % bytes.len();
            if delete { bytes.remove(pos); } else { bytes[pos] = byte; }
            if let Err(e) = Scene::parse("r.ron", &String::from_utf8_lossy(&bytes)) {
                prop_assert!(e.to_string().starts_with("r.ron"), "{}", e);
            }
        }

        #[test]
        fn mutations_never_panic(pos in 0usize..3000, byte in any::<u8>()) {
            let mut bytes = valid().into_bytes();
            let pos = pos % bytes.len();
            bytes[pos] = byte;
            if let Err(e) = Scene::parse("m.ron", &String::from_utf8_lossy(&bytes)) {
                prop_assert!(e.to_string().starts_with("m.ron"), "{}", e);
            }
        }
    }
}
